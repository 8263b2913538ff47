# Images for the emulated Cortex-M7 board (qemu-system-arm -M mps2-an500) and their tests.
set(BOARD_LD ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
set(QEMU_RUN ${PROJECT_SOURCE_DIR}/toolchain/qemu-run.sh)

add_library(board_mps2_an500 STATIC startup.cpp semihosting.cpp stack_guard.cpp icount.cpp call_main.c)
target_include_directories(board_mps2_an500 PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                           $<INSTALL_INTERFACE:include/slowfeat/board/mps2_an500>
                           PRIVATE ${PROJECT_SOURCE_DIR}/firmware_core/include)
target_compile_options(board_mps2_an500 PRIVATE -fstack-usage)
target_link_libraries(board_mps2_an500 PRIVATE $<BUILD_INTERFACE:slowfeat_warnings>)
# Whoever links the board gets its memory map, and its vector table even from the archive.
target_link_options(board_mps2_an500 INTERFACE
                    -T$<BUILD_INTERFACE:${BOARD_LD}>$<INSTALL_INTERFACE:$<INSTALL_PREFIX>/share/slowfeat/mps2_an500.ld>
                    "LINKER:--undefined=g_vector_table")

# slowfeat_board_image(NAME SOURCES... [DEFINES ...]): a linked image with the heap trap.
function(slowfeat_board_image name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEFINES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${BOARD_LD})
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  target_compile_options(${name} PRIVATE -fstack-usage)
  # --whole-archive keeps the vector table and handlers that nothing references by name.
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} -Wl,--whole-archive board_mps2_an500 -Wl,--no-whole-archive
                        firmware_heap_trap slowfeat_warnings m)
  target_link_options(${name} PRIVATE -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map -Wl,--print-memory-usage)
endfunction()

slowfeat_board_image(selftest SOURCES selftest_main.cpp LIBS firmware_selftest)
slowfeat_board_image(selftest_deliberate_failure SOURCES selftest_main.cpp LIBS firmware_selftest
                     DEFINES SF_SELFTEST_DELIBERATE_FAILURE)
slowfeat_board_image(probe_heap SOURCES probe_main.cpp DEFINES SF_PROBE_HEAP)
slowfeat_board_image(probe_usage_fault SOURCES probe_main.cpp DEFINES SF_PROBE_USAGE_FAULT)
slowfeat_board_image(probe_exit_status SOURCES probe_main.cpp DEFINES SF_PROBE_EXIT_STATUS)
slowfeat_board_image(probe_stack_overflow SOURCES probe_main.cpp DEFINES SF_PROBE_STACK_OVERFLOW)
slowfeat_board_image(probe_stack_overflow_hardfault SOURCES probe_main.cpp DEFINES SF_PROBE_STACK_OVERFLOW_HARDFAULT)
slowfeat_board_image(probe_stack_canary SOURCES probe_main.cpp DEFINES SF_PROBE_STACK_CANARY)

# The self-test itself: every firmware_core check on the emulated controller.
add_test(NAME firmware.selftest COMMAND ${QEMU_RUN} $<TARGET_FILE:selftest>)
set_tests_properties(firmware.selftest PROPERTIES
                     PASS_REGULAR_EXPRESSION "selftest: [0-9]+ checks, 0 failures\nstack: [0-9]+ of 65536 bytes used, MPU guard active")
# Tests of the harness: a failing check, a fault, heap use and an exit status must each reach CTest.
add_test(NAME firmware.harness.failing_check_fails
         COMMAND ${QEMU_RUN} --expect-exit 1 $<TARGET_FILE:selftest_deliberate_failure>)
set_tests_properties(firmware.harness.failing_check_fails PROPERTIES
                     PASS_REGULAR_EXPRESSION "FAIL harness.deliberate_failure: 1 \\+ 1 == 3")
add_test(NAME firmware.harness.heap_use_traps COMMAND ${QEMU_RUN} --expect-exit 99 $<TARGET_FILE:probe_heap>)
add_test(NAME firmware.harness.fault_exits COMMAND ${QEMU_RUN} --expect-exit 106 $<TARGET_FILE:probe_usage_fault>)
add_test(NAME firmware.harness.exit_status_passes COMMAND ${QEMU_RUN} --expect-exit 42 $<TARGET_FILE:probe_exit_status>)
# The stack guard (stack_guard.h): endless recursion must fault in the MPU guard and report it.
add_test(NAME firmware.harness.stack_overflow_reported
         COMMAND ${QEMU_RUN} --expect-exit 98 $<TARGET_FILE:probe_stack_overflow>)
set_tests_properties(firmware.harness.stack_overflow_reported PROPERTIES
                     PASS_REGULAR_EXPRESSION "stack overflow: MemManage fault .*inside the stack guard.*exit status 98, as expected")
add_test(NAME firmware.harness.stack_overflow_reported_from_hardfault
         COMMAND ${QEMU_RUN} --expect-exit 98 $<TARGET_FILE:probe_stack_overflow_hardfault>)
set_tests_properties(firmware.harness.stack_overflow_reported_from_hardfault PROPERTIES
                     PASS_REGULAR_EXPRESSION "stack overflow: HardFault .*exit status 98, as expected")
add_test(NAME firmware.harness.stack_canary_checked
         COMMAND ${QEMU_RUN} --expect-exit 98 $<TARGET_FILE:probe_stack_canary>)
set_tests_properties(firmware.harness.stack_canary_checked PROPERTIES
                     PASS_REGULAR_EXPRESSION "stack overflow: return from main: the canary .*exit status 98, as expected")

# Budgets: flash, RAM and stack frames of the self-test image against firmware_core/budgets.txt.
set(BUDGET_SH ${PROJECT_SOURCE_DIR}/tools/budget.sh)
add_test(NAME firmware.budget
         COMMAND ${BUDGET_SH} --check ${PROJECT_SOURCE_DIR}/firmware_core/budgets.txt
                 $<TARGET_FILE:selftest> ${PROJECT_BINARY_DIR})
# The budget check must fail against budgets that are too small.
add_test(NAME firmware.budget.detects_overrun
         COMMAND ${BUDGET_SH} --check ${CMAKE_CURRENT_SOURCE_DIR}/tiny_budgets.txt
                 $<TARGET_FILE:selftest> ${PROJECT_BINARY_DIR})
set_tests_properties(firmware.budget.detects_overrun PROPERTIES
                     PASS_REGULAR_EXPRESSION "OVER BUDGET: flash_bytes.*OVER BUDGET: ram_bytes.*OVER BUDGET: max_stack_frame_bytes")
# No allocator may be linked into an image: the symbols must be absent.
add_test(NAME firmware.no_allocator_linked
         COMMAND ${PROJECT_SOURCE_DIR}/tools/check_no_allocator.sh $<TARGET_FILE:selftest>)

# int8 instruction-count benchmark (tools/qemu_icount/icount.py): random weights, per-layer marks.
slowfeat_board_image(quant_bench SOURCES quant_bench_main.cpp LIBS firmware_core)
slowfeat_board_image(quant_bench_compact SOURCES quant_bench_main.cpp LIBS firmware_core DEFINES SF_BENCH_COMPACT)
include(controller.cmake)
