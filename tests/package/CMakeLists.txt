# The installed package as its users meet it: `cmake --install` into a prefix inside the build
# tree, then consumer projects configured against that prefix alone (find_package), built and
# run; on the host also `import slowfeat` from the installed Python package.
set(package_prefix ${CMAKE_BINARY_DIR}/package-test/prefix)
add_test(NAME package.install
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DPREFIX=${package_prefix}
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/install_and_check.cmake)
set_tests_properties(package.install PROPERTIES FIXTURES_SETUP slowfeat_package)

# The consumer tests pass on the program's own verdict ("ok"; a regular expression overrides
# the exit status in CTest). Consumer builds use this build's compiler, build type and flags (the sanitizer flags in
# host-asan), nothing from this project's CMake state.
set(consumer_options -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    "-DCMAKE_CXX_FLAGS=${CMAKE_CXX_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}")
if(CMAKE_CROSSCOMPILING)
  # A cross build looks for packages below CMAKE_FIND_ROOT_PATH only.
  list(APPEND consumer_options -DCMAKE_TOOLCHAIN_FILE=${CMAKE_TOOLCHAIN_FILE} -DCMAKE_FIND_ROOT_PATH=${package_prefix})
  set(consumer cortex_m7)
  set(run_consumer ${PROJECT_SOURCE_DIR}/toolchain/qemu-run.sh ${CMAKE_CURRENT_BINARY_DIR}/cortex_m7/consumer.elf)
  set(consumer_output "consumer: forward q\\[0\\] = .* incsfa: 16 samples, .*: ok")
else()
  list(APPEND consumer_options -DCMAKE_PREFIX_PATH=${package_prefix})
  set(consumer host)
  set(run_consumer ${CMAKE_CURRENT_BINARY_DIR}/host/consumer)
  set(consumer_output "consumer: 24 frames from the twin, forward q\\[0\\] = .* incsfa: 24 samples, .*: ok")
endif()
add_test(NAME package.consumer_${consumer}
         COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/${consumer}
                 ${CMAKE_CURRENT_BINARY_DIR}/${consumer} --build-generator ${CMAKE_GENERATOR}
                 --build-makeprogram ${CMAKE_MAKE_PROGRAM} --build-options ${consumer_options}
                 --test-command ${run_consumer})
set_tests_properties(package.consumer_${consumer} PROPERTIES FIXTURES_REQUIRED slowfeat_package
                     FIXTURES_SETUP slowfeat_consumer PASS_REGULAR_EXPRESSION "${consumer_output}")
if(CMAKE_CROSSCOMPILING)
  # The consumer image links no allocator, and one that allocates hits the package's heap trap.
  add_test(NAME package.consumer_cortex_m7.no_allocator_linked
           COMMAND ${PROJECT_SOURCE_DIR}/tools/check_no_allocator.sh ${CMAKE_CURRENT_BINARY_DIR}/cortex_m7/consumer.elf)
  add_test(NAME package.consumer_cortex_m7.heap_use_traps
           COMMAND ${PROJECT_SOURCE_DIR}/toolchain/qemu-run.sh --expect-exit 99 ${CMAKE_CURRENT_BINARY_DIR}/cortex_m7/heap_probe.elf)
  set_tests_properties(package.consumer_cortex_m7.no_allocator_linked package.consumer_cortex_m7.heap_use_traps
                       PROPERTIES FIXTURES_REQUIRED slowfeat_consumer)
  set_tests_properties(package.consumer_cortex_m7.heap_use_traps PROPERTIES
                       PASS_REGULAR_EXPRESSION "FATAL: heap use on the controller: malloc called from 0x[0-9a-f]+.*addr2line.*exit status 99, as expected")
endif()

if(CMAKE_CROSSCOMPILING)
  # examples/firmware as a user builds it: exported with the host program (the controller's
  # policies come from the same one, firmware_core/targets/mps2_an500/controller.cmake),
  # configured against the package, run under QEMU; the board's numbers are the host's.
  if(SLOWFEAT_HOST_SLOWFEAT)
    set(example_host_slowfeat ${SLOWFEAT_HOST_SLOWFEAT})
  else()
    set(example_host_slowfeat ${SLOWFEAT_HOST_BUILD_DIR}/host_sim/slowfeat)
  endif()
  add_test(NAME package.firmware_example
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/firmware_example.py ${example_host_slowfeat}
                   ${CMAKE_TOOLCHAIN_FILE} ${package_prefix} ${PROJECT_SOURCE_DIR}/examples/firmware
                   ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/frames.npy
                   ${CMAKE_CURRENT_BINARY_DIR}/firmware_example)
  set_tests_properties(package.firmware_example PROPERTIES FIXTURES_REQUIRED slowfeat_package
                       PASS_REGULAR_EXPRESSION "firmware example: [0-9]+ Q-values and action [0-9]+ equal to the host's: ok")

  # The package checks the consumer's target by its instructions, not by names: a Cortex-M7
  # toolchain that calls its processor "cortex-m7" is accepted; a Cortex-M4 hard-float one
  # is refused, naming the double-precision instructions it lacks.
  foreach(case cortex_m7_named cortex_m4_hard_float)
    add_test(NAME package.target_check.${case}
             COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/cortex_m7 -B ${CMAKE_CURRENT_BINARY_DIR}/target_${case}
                     -G ${CMAKE_GENERATOR} -DCMAKE_TOOLCHAIN_FILE=${CMAKE_CURRENT_SOURCE_DIR}/toolchains/${case}.cmake
                     -DCMAKE_FIND_ROOT_PATH=${package_prefix})
    set_tests_properties(package.target_check.${case} PROPERTIES FIXTURES_REQUIRED slowfeat_package)
  endforeach()
  set_tests_properties(package.target_check.cortex_m7_named PROPERTIES PASS_REGULAR_EXPRESSION "Build files have been written")
  set_tests_properties(package.target_check.cortex_m4_hard_float PROPERTIES
                       # (CMake wraps the message: the words may be split by line breaks.)
                       PASS_REGULAR_EXPRESSION "uses[ \t\r\n]+double-precision[ \t\r\n]+floating-point[ \t\r\n]+instructions[ \t\r\n]+\\(__ARM_FP[ \t\r\n]+14\\)[ \t\r\n]+that[ \t\r\n]+the[ \t\r\n]+project's[ \t\r\n]+target[ \t\r\n]+lacks")
endif()

if(TARGET slowfeat_python)
  set(python_env PYTHONDONTWRITEBYTECODE=1 ${SLOWFEAT_PYTHON_SANITIZER_ENV})
  add_test(NAME package.python_import
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python_import.py ${package_prefix}
                   ${SLOWFEAT_PYTHON_INSTALL_DIR})
  set_tests_properties(package.python_import PROPERTIES FIXTURES_REQUIRED slowfeat_package
                       ENVIRONMENT "${python_env}")
endif()
