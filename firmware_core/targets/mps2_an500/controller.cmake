# The controller program (controller_main.cpp) for the paper-size and compact int8 policies,
# and its tests: bit-exact agreement with the host, budgets (flash, RAM, stack, instructions per
# inference and per learning step), and the budget check failing when a budget is too small.
#
# The policies are made at build time the way a user makes them, by the host `slowfeat`
# program: frames recorded from the twin, weights (paper: `net init`; compact: the committed
# golden weights; transfer: SFA fitted on the compact source's hidden layer), `slowfeat export`
# for the C++ arrays, and `slowfeat quant forward --raw` for the host's side of the comparison.
# The host program comes from the host preset's build tree (built here when missing or stale);
# SLOWFEAT_HOST_SLOWFEAT names another one.
set(SLOWFEAT_HOST_BUILD_DIR ${PROJECT_SOURCE_DIR}/build/host CACHE PATH "host build tree that provides slowfeat")
set(SLOWFEAT_HOST_SLOWFEAT "" CACHE FILEPATH "host slowfeat program (default: built in SLOWFEAT_HOST_BUILD_DIR)")
find_program(SLOWFEAT_HOST_CC NAMES cc gcc REQUIRED)
find_program(SLOWFEAT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

if(SLOWFEAT_HOST_SLOWFEAT)
  set(HOST_SLOWFEAT ${SLOWFEAT_HOST_SLOWFEAT})
  add_custom_target(host_slowfeat)
else()
  set(HOST_SLOWFEAT ${SLOWFEAT_HOST_BUILD_DIR}/host_sim/slowfeat)
  add_custom_target(host_slowfeat
    COMMAND sh -c "test -f '${SLOWFEAT_HOST_BUILD_DIR}/CMakeCache.txt' || ${CMAKE_COMMAND} --preset host >/dev/null"
    COMMAND ${CMAKE_COMMAND} --build ${SLOWFEAT_HOST_BUILD_DIR} --target slowfeat
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    BYPRODUCTS ${HOST_SLOWFEAT}
    COMMENT "host slowfeat (for the controller's policies)"
    USES_TERMINAL)
endif()

set(GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(STREAM ${GEN}/stream)
set(GOLDEN_COMPACT ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights)

# The frame stream every controller test runs on: both tasks, 128 frames each.
add_custom_command(OUTPUT ${STREAM}/frames.npy ${STREAM}/lengths.npy
  COMMAND ${HOST_SLOWFEAT} quant record --out ${STREAM} --frames-per-task 128 --seed 7
  DEPENDS host_slowfeat ${HOST_SLOWFEAT}
  COMMENT "recording the controller's test frames")

# slowfeat_policy_export(NAME INPUT DEPENDS...): DIR ${GEN}/NAME with policy_model.{h,cpp},
# policy.sfb and expected.bin (the host's int8 outputs on the stream).
function(slowfeat_policy_export name input)
  set(dir ${GEN}/${name})
  add_custom_command(OUTPUT ${dir}/policy_model.cpp ${dir}/policy_model.h ${dir}/policy.sfb
    COMMAND ${HOST_SLOWFEAT} export ${input} --quantize int8 --calibration ${STREAM}/frames.npy --out ${dir}
    DEPENDS host_slowfeat ${HOST_SLOWFEAT} ${STREAM}/frames.npy ${ARGN}
    COMMENT "slowfeat export ${name}")
  add_custom_command(OUTPUT ${dir}/expected.bin
    COMMAND ${HOST_SLOWFEAT} quant forward --model ${dir}/policy.sfb --frames ${STREAM}/frames.npy --raw ${dir}/expected.bin
    DEPENDS ${dir}/policy.sfb ${STREAM}/frames.npy
    COMMENT "host int8 outputs of ${name}")
  add_custom_target(policy_${name} DEPENDS ${dir}/policy_model.cpp ${dir}/expected.bin)
endfunction()

# Paper size: freshly initialised weights (the learning driver's checkpoints replace them).
add_custom_command(OUTPUT ${GEN}/paper_weights/0.weight.npy
  COMMAND ${HOST_SLOWFEAT} net init --config paper --seed 1 --out ${GEN}/paper_weights
  DEPENDS host_slowfeat ${HOST_SLOWFEAT})
slowfeat_policy_export(paper ${GEN}/paper_weights ${GEN}/paper_weights/0.weight.npy)
slowfeat_policy_export(compact ${GOLDEN_COMPACT})
# Transfer (compact): SFA (k = 8) of the golden source's hidden layer on the stream; a fresh
# new network with 8 extra inputs; a run directory with the manifest a training run writes
# (experiment/run_dir.h: its transfer_inputs name the frozen source and the projection).
set(TR ${GEN}/transfer_run)
file(MAKE_DIRECTORY ${TR}/checkpoints)
file(WRITE ${TR}/run.json "{\"format\": \"slowfeat.run\", \"version\": 1, \"stage\": \"train\", \"config\": {}, \"transfer_inputs\": {\"mode\": \"sfa\", \"source_model\": \"${GOLDEN_COMPACT}\", \"projection\": \"sfa/projection.sfb\"}}\n")
add_custom_command(OUTPUT ${TR}/sfa/projection.sfb ${TR}/checkpoints/episode-000001.sfb
  COMMAND ${HOST_SLOWFEAT} net forward --weights ${GOLDEN_COMPACT} --frames ${STREAM}/frames.npy --out ${TR}/q.npy --hidden ${TR}/hidden.npy
  COMMAND ${HOST_SLOWFEAT} features fit --method sfa --input ${TR}/hidden.npy --lengths ${STREAM}/lengths.npy -k 8 --out ${TR}/sfa
  COMMAND ${HOST_SLOWFEAT} net init --config compact --extra 8 --seed 2 --out ${TR}/new_net
  COMMAND ${HOST_SLOWFEAT} net import --weights ${TR}/new_net --out ${TR}/checkpoints/episode-000001.sfb
  DEPENDS host_slowfeat ${HOST_SLOWFEAT} ${STREAM}/frames.npy ${STREAM}/lengths.npy
  COMMENT "transfer run (compact, SFA k = 8)")
slowfeat_policy_export(compact_transfer ${TR} ${TR}/sfa/projection.sfb ${TR}/checkpoints/episode-000001.sfb)

# The instruction-count plugin for QEMU (host C compiler).
set(ICOUNT_PLUGIN ${CMAKE_CURRENT_BINARY_DIR}/icount_plugin.so)
add_custom_command(OUTPUT ${ICOUNT_PLUGIN}
  COMMAND ${SLOWFEAT_HOST_CC} -O2 -shared -fPIC -fvisibility=hidden -Wall -Werror
          ${PROJECT_SOURCE_DIR}/tools/qemu_icount/icount_plugin.c -o ${ICOUNT_PLUGIN}
  DEPENDS ${PROJECT_SOURCE_DIR}/tools/qemu_icount/icount_plugin.c)
add_custom_target(icount_plugin ALL DEPENDS ${ICOUNT_PLUGIN})

set(MEASURE ${PROJECT_SOURCE_DIR}/tools/qemu_icount/controller_measure.py)
set(BUDGETS_DIR ${PROJECT_SOURCE_DIR}/firmware_core)

# slowfeat_controller(NAME ARENA_BUDGET LEARNER_ARENA [DEFINES...]): image controller_NAME and
# its tests firmware.controller.NAME{,.matches_host,.budget}.
function(slowfeat_controller name arena_budget learner_arena)
  set(dir ${GEN}/${name})
  slowfeat_board_image(controller_${name}
    SOURCES controller_main.cpp npy_stream.cpp ${dir}/policy_model.cpp
    LIBS firmware_core
    DEFINES SF_ARENA_BUDGET_BYTES=${arena_budget} SF_LEARNER_ARENA_BYTES=${learner_arena} ${ARGN})
  target_include_directories(controller_${name} PRIVATE ${dir})
  add_dependencies(controller_${name} policy_${name} icount_plugin)
  set(run ${CMAKE_CURRENT_BINARY_DIR}/controller_${name}_run)
  add_test(NAME firmware.controller.${name}
           COMMAND ${SLOWFEAT_PYTHON} ${MEASURE} $<TARGET_FILE:controller_${name}> --stream ${STREAM}
                   --out ${run} --plugin-dir ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(firmware.controller.${name} PROPERTIES FIXTURES_SETUP controller_${name} TIMEOUT 600)
  add_test(NAME firmware.controller.${name}.matches_host
           COMMAND ${CMAKE_COMMAND} -E compare_files ${run}/outputs.bin ${dir}/expected.bin)
  set_tests_properties(firmware.controller.${name}.matches_host PROPERTIES FIXTURES_REQUIRED controller_${name})
  add_test(NAME firmware.controller.${name}.budget
           COMMAND ${BUDGET_SH} --check ${BUDGETS_DIR}/budgets_${name}.txt --measured ${run}/measured.txt
                   $<TARGET_FILE:controller_${name}> ${PROJECT_BINARY_DIR})
  set_tests_properties(firmware.controller.${name}.budget PROPERTIES FIXTURES_REQUIRED controller_${name})
  add_test(NAME firmware.controller.${name}.no_allocator_linked
           COMMAND ${PROJECT_SOURCE_DIR}/tools/check_no_allocator.sh $<TARGET_FILE:controller_${name}>)
endfunction()

slowfeat_controller(paper 32768 262144 SF_LEARNER_REPLAY=200)
slowfeat_controller(compact 16384 196608)
# The transfer configuration runs two compact networks on one frame: the frame (12 KiB) must
# outlive the source CNN, so the first convolutions cannot overwrite it in place as they do in
# a single network; its arena budget is 24 KiB (the 16 KiB target is the compact policy's).
slowfeat_controller(compact_transfer 24576 196608)

# The budget check must fail when a measured budget (instructions per inference, learning step,
# arena) is set below the measurement.
add_test(NAME firmware.controller.budget.detects_overrun
         COMMAND ${BUDGET_SH} --check ${CMAKE_CURRENT_SOURCE_DIR}/tiny_controller_budgets.txt
                 --measured ${CMAKE_CURRENT_BINARY_DIR}/controller_compact_run/measured.txt
                 $<TARGET_FILE:controller_compact> ${PROJECT_BINARY_DIR})
set_tests_properties(firmware.controller.budget.detects_overrun PROPERTIES FIXTURES_REQUIRED controller_compact
  PASS_REGULAR_EXPRESSION "OVER BUDGET: instructions_per_inference.*OVER BUDGET: instructions_per_learning_step.*OVER BUDGET: inference_arena_bytes")

# Hardware in the loop (`slowfeat hil`, docs/controller.md): hil_main.cpp with a source
# network's export in flash (the compact one above: the committed golden weights) and the
# on-device learner in RAM. The host runs the twin and drives it over named pipes.
# -DSLOWFEAT_HIL_EXPORT=DIR (a `slowfeat export ... --out DIR` of a trained source) builds
# controller_hil_user.elf from that export: the image a user would flash.
set(SLOWFEAT_HIL_EXPORT "" CACHE PATH "a `slowfeat export` directory to build controller_hil_user.elf from")
set(HIL_LEARNER_ARENA 196608)  # = the controller.learner_arena_bytes default of `slowfeat train`
function(slowfeat_hil_image name export_dir)
  slowfeat_board_image(controller_hil_${name}
    SOURCES hil_main.cpp ${export_dir}/policy_model.cpp
    LIBS firmware_core
    DEFINES SF_LEARNER_ARENA_BYTES=${HIL_LEARNER_ARENA})
  target_include_directories(controller_hil_${name} PRIVATE ${export_dir})
  add_dependencies(controller_hil_${name} icount_plugin)
endfunction()
slowfeat_hil_image(compact ${GEN}/compact)
add_dependencies(controller_hil_compact policy_compact)
if(SLOWFEAT_HIL_EXPORT)
  slowfeat_hil_image(user ${SLOWFEAT_HIL_EXPORT})
endif()

# The board's actions, rewards and final head weights equal the host's controller agent step by
# step and a `slowfeat train --transfer controller` run of the same seed and configurations
# (tools/qemu_icount/hil_check.py, 3 short episodes); its budgets (RAM, learning step) hold.
set(HIL_RUN ${CMAKE_CURRENT_BINARY_DIR}/controller_hil_compact_run)
add_test(NAME firmware.controller.hil.matches_host
         COMMAND ${SLOWFEAT_PYTHON} ${PROJECT_SOURCE_DIR}/tools/qemu_icount/hil_check.py --slowfeat ${HOST_SLOWFEAT}
                 --image $<TARGET_FILE:controller_hil_compact> --source ${GEN}/compact/policy.sfb
                 --weights ${GOLDEN_COMPACT} --out ${HIL_RUN})
set_tests_properties(firmware.controller.hil.matches_host PROPERTIES FIXTURES_SETUP controller_hil TIMEOUT 600)
add_test(NAME firmware.controller.hil.budget
         COMMAND ${BUDGET_SH} --check ${BUDGETS_DIR}/budgets_hil_compact.txt --measured ${HIL_RUN}/measured.txt
                 $<TARGET_FILE:controller_hil_compact> ${PROJECT_BINARY_DIR})
set_tests_properties(firmware.controller.hil.budget PROPERTIES FIXTURES_REQUIRED controller_hil)
add_test(NAME firmware.controller.hil.no_allocator_linked
         COMMAND ${PROJECT_SOURCE_DIR}/tools/check_no_allocator.sh $<TARGET_FILE:controller_hil_compact>)
