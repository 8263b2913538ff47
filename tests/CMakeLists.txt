include(GoogleTest)

# Counting allocator for no-heap tests (see support/alloc_counter.h).
add_library(slowfeat_alloc_counter STATIC support/alloc_counter.cpp)
target_include_directories(slowfeat_alloc_counter PUBLIC support)
target_link_options(slowfeat_alloc_counter INTERFACE -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc)

# slowfeat_test(NAME SOURCES... LIBS ...): one GoogleTest executable, tests discovered at run time.
function(slowfeat_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main slowfeat_warnings)
  target_compile_definitions(${name} PRIVATE SLOWFEAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

slowfeat_test(core_test
  SOURCES firmware_core/selftest_host_test.cpp firmware_core/core/blob_test.cpp firmware_core/core/crc32_test.cpp
          firmware_core/core/rng_test.cpp firmware_core/core/arena_test.cpp
  LIBS firmware_core firmware_selftest)
slowfeat_test(no_heap_test SOURCES firmware_core/no_heap_test.cpp LIBS firmware_core slowfeat_alloc_counter)
# Bad arguments for every public firmware_core entry point, and the check that each function
# the library defines has such a case (docs/firmware.md, "Argument checks").
# One source per module of firmware_core/src (tests/firmware_core/entry_points/entry_points.h).
slowfeat_test(entry_points_test
  SOURCES firmware_core/entry_points/runner.cpp firmware_core/entry_points/core.cpp
          firmware_core/entry_points/features.cpp firmware_core/entry_points/nn.cpp
          firmware_core/entry_points/nn_bf16.cpp firmware_core/entry_points/quant.cpp
          firmware_core/entry_points/rl.cpp
  LIBS firmware_core)
add_test(NAME firmware_core.entry_points_listed
         COMMAND ${PROJECT_SOURCE_DIR}/tools/check_entry_point_cases.sh ${CMAKE_NM} $<TARGET_FILE:firmware_core>
                 ${CMAKE_CURRENT_SOURCE_DIR}/firmware_core/entry_points)
slowfeat_test(npy_test SOURCES host_sim/npy_test.cpp LIBS host_io)
slowfeat_test(gif_test SOURCES host_sim/gif_test.cpp LIBS host_io host_sim)

# The command-line program: help, version and errors.
add_test(NAME app.version COMMAND slowfeat --version)
set_tests_properties(app.version PROPERTIES PASS_REGULAR_EXPRESSION "^slowfeat ${PROJECT_VERSION}")
add_test(NAME app.help COMMAND slowfeat --help)
set_tests_properties(app.help PROPERTIES PASS_REGULAR_EXPRESSION "selftest")
add_test(NAME app.unknown_command_fails COMMAND slowfeat frobnicate)
set_tests_properties(app.unknown_command_fails PROPERTIES WILL_FAIL TRUE)
add_test(NAME app.selftest COMMAND slowfeat selftest)
set_tests_properties(app.selftest PROPERTIES PASS_REGULAR_EXPRESSION "selftest: [0-9]+ checks, 0 failures")

# host_sim: the planar UR10 twin.
slowfeat_test(sim_test
  SOURCES sim/ur10_kinematics_test.cpp sim/geometry_test.cpp sim/config_test.cpp
          sim/env_test.cpp sim/rasterizer_test.cpp sim/tip_motion_test.cpp
  LIBS host_sim)
slowfeat_test(sim_no_alloc_test SOURCES sim/no_alloc_test.cpp LIBS host_sim slowfeat_alloc_counter)
add_test(NAME app.render_writes_frames
  COMMAND slowfeat render --task secondary --config-seed 4 --steps 20 --every 5 --out ${CMAKE_CURRENT_BINARY_DIR}/app_render)
set_tests_properties(app.render_writes_frames PROPERTIES PASS_REGULAR_EXPRESSION "render: secondary, policy scripted .epsilon 0.00., 20 steps.*episode.png")
add_test(NAME app.render_refuses_a_missing_policy
  COMMAND slowfeat render --policy ${CMAKE_CURRENT_BINARY_DIR}/no/such/run --out ${CMAKE_CURRENT_BINARY_DIR}/app_render_bad)
set_tests_properties(app.render_refuses_a_missing_policy PROPERTIES
  PASS_REGULAR_EXPRESSION "slowfeat: error: --policy: policy '[^']*/no/such/run' is neither")
add_test(NAME app.rollout_replays_actions
  COMMAND slowfeat rollout --task primary --configs ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_config_primary.json
          --actions ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_actions.npy --out ${CMAKE_CURRENT_BINARY_DIR}/app_rollout)
set_tests_properties(app.rollout_replays_actions PROPERTIES PASS_REGULAR_EXPRESSION "rollout: 1 episodes, 39 frames")
add_test(NAME app.rollout_rejects_bad_action
  COMMAND slowfeat rollout --task primary --configs ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_config_primary.json
          --actions ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_actions_bad.npy --out ${CMAKE_CURRENT_BINARY_DIR}/app_rollout_bad)
set_tests_properties(app.rollout_rejects_bad_action PROPERTIES PASS_REGULAR_EXPRESSION "entry \\[0, 5\\] = 9")
add_test(NAME app.rollout_rejects_unknown_task
  COMMAND slowfeat rollout --task tertiary --configs ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_config_primary.json
          --actions ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_actions.npy --out ${CMAKE_CURRENT_BINARY_DIR}/app_rollout_bad)
set_tests_properties(app.rollout_rejects_unknown_task PROPERTIES PASS_REGULAR_EXPRESSION "--task: unknown task 'tertiary'")
add_test(NAME app.rollout_rejects_task_mismatch
  COMMAND slowfeat rollout --task secondary --configs ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_config_primary.json
          --actions ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_actions.npy --out ${CMAKE_CURRENT_BINARY_DIR}/app_rollout_bad)
set_tests_properties(app.rollout_rejects_task_mismatch PROPERTIES WILL_FAIL TRUE)
# The twin checked from outside: replay two episodes (goal reached; truncated at 200) and let
# an independent numpy script recompute rewards, flags, distances and FK of the joint angles.
add_test(NAME app.rollout_two_episodes
  COMMAND slowfeat rollout --task primary --configs ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_configs_primary.json
          --actions ${PROJECT_SOURCE_DIR}/tests/data/sim/rollout_actions_2x200.npy --out ${CMAKE_CURRENT_BINARY_DIR}/app_rollout2)
set_tests_properties(app.rollout_two_episodes PROPERTIES FIXTURES_SETUP sim_rollout2
  PASS_REGULAR_EXPRESSION "rollout: 2 episodes, 230 frames")
add_test(NAME sim.rollout_checked_by_numpy
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/sim/check_rollout.py ${CMAKE_CURRENT_BINARY_DIR}/app_rollout2 --task primary)
set_tests_properties(sim.rollout_checked_by_numpy PROPERTIES FIXTURES_REQUIRED sim_rollout2)
# Features: PCA, SFA, IncSFA, projections (golden data under tests/data/features).
slowfeat_test(features_test
  SOURCES features/batch_test.cpp features/incsfa_test.cpp features/projection_test.cpp
  LIBS firmware_core host_io)
slowfeat_test(features_no_heap_test SOURCES features/no_heap_test.cpp LIBS firmware_core slowfeat_alloc_counter)
# `slowfeat features`: fit on the golden set, apply in Q15, refuse a k above the rank.
set(FEATURES_DATA ${PROJECT_SOURCE_DIR}/tests/data/features)
add_test(NAME app.features.fit_sfa
         COMMAND slowfeat features fit --method sfa --input ${FEATURES_DATA}/x.npy
                 --lengths ${FEATURES_DATA}/lengths.npy -k 8 --out ${CMAKE_CURRENT_BINARY_DIR}/features_cli)
set_tests_properties(app.features.fit_sfa PROPERTIES PASS_REGULAR_EXPRESSION "sfa: D=24 k=8 T=900 trajectories=3 rank=23"
                     FIXTURES_SETUP features_cli)
# IncSFA reports the whitening rank its spectrum left (9 of the 23 live directions after one pass
# over 900 samples), not the 24 components allotted, and says which outputs are 0.
add_test(NAME app.features.fit_incsfa_reports_its_rank
         COMMAND slowfeat features fit --method incsfa --input ${FEATURES_DATA}/x.npy
                 --lengths ${FEATURES_DATA}/lengths.npy -k 24 --out ${CMAKE_CURRENT_BINARY_DIR}/features_cli_incsfa)
set_tests_properties(app.features.fit_incsfa_reports_its_rank PROPERTIES
                     PASS_REGULAR_EXPRESSION "incsfa: D=24 k=24 T=900 trajectories=3 rank=9 fit[^\n]*\nincsfa: the whitening kept 9 directions[^\n]*outputs 10-24 are 0")
add_test(NAME app.features.apply_q15
         COMMAND slowfeat features apply --projection ${CMAKE_CURRENT_BINARY_DIR}/features_cli/projection.sfb
                 --input ${FEATURES_DATA}/x.npy --out ${CMAKE_CURRENT_BINARY_DIR}/features_cli/y_q15.npy --fixed-point)
set_tests_properties(app.features.apply_q15 PROPERTIES PASS_REGULAR_EXPRESSION "Q15 apply: max" FIXTURES_REQUIRED features_cli)
add_test(NAME app.features.k_above_rank_fails
         COMMAND slowfeat features fit --method sfa --input ${FEATURES_DATA}/x.npy
                 --lengths ${FEATURES_DATA}/lengths.npy -k 24 --out ${CMAKE_CURRENT_BINARY_DIR}/features_cli_bad)
set_tests_properties(app.features.k_above_rank_fails PROPERTIES WILL_FAIL TRUE)
# Bytes past the declared end of a projection blob or an .npy file are refused, naming the file.
add_test(NAME app.features.trailing_bytes_refused
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/features/trailing_bytes_cli.py $<TARGET_FILE:slowfeat>
                 ${CMAKE_CURRENT_BINARY_DIR}/features_cli/projection.sfb ${FEATURES_DATA}/x.npy
                 ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/frames.npy
                 ${CMAKE_CURRENT_BINARY_DIR}/features_trailing)
set_tests_properties(app.features.trailing_bytes_refused PROPERTIES FIXTURES_REQUIRED features_cli)
# The Q-network and the DQN learner (docs/network.md).
slowfeat_test(nn_test
  SOURCES nn/cnn_golden_test.cpp nn/gradcheck_test.cpp nn/bf16_test.cpp nn/linear_adam_test.cpp
  LIBS firmware_core host_io)
target_include_directories(nn_test PRIVATE nn)
slowfeat_test(rl_test
  SOURCES rl/dqn_test.cpp
  LIBS firmware_core host_net)
target_include_directories(rl_test PRIVATE nn rl)
# The on-device learner (rl/feature_dqn.h, rl/slow_feature_learner.h), no heap after init.
slowfeat_test(rl_learner_test
  SOURCES rl/slow_feature_learner_test.cpp
  LIBS firmware_core slowfeat_alloc_counter)
slowfeat_test(nn_no_heap_test
  SOURCES nn/nn_no_heap_test.cpp
  LIBS firmware_core host_net slowfeat_alloc_counter)
target_include_directories(nn_no_heap_test PRIVATE nn rl)
slowfeat_test(net_io_test
  SOURCES host_sim/net_io_test.cpp
  LIBS firmware_core host_net host_io)
target_include_directories(net_io_test PRIVATE nn)
# `slowfeat quant` on the host: record frames, export the compact golden network to int8 on
# them, compare int8 with float per task; a task file of the wrong length is refused naming it.
set(QUANT_CLI ${CMAKE_CURRENT_BINARY_DIR}/app_quant)
add_test(NAME app.quant.record COMMAND slowfeat quant record --out ${QUANT_CLI}/frames --frames-per-task 16 --seed 3)
set_tests_properties(app.quant.record PROPERTIES FIXTURES_SETUP quant_frames
  PASS_REGULAR_EXPRESSION "quant record: 32 frames")
add_test(NAME app.quant.export
  COMMAND slowfeat export ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights --quantize int8
          --calibration ${QUANT_CLI}/frames/frames.npy --out ${QUANT_CLI}/int8)
set_tests_properties(app.quant.export PROPERTIES FIXTURES_REQUIRED quant_frames FIXTURES_SETUP quant_model)
add_test(NAME app.quant.compare
  COMMAND slowfeat quant compare ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights --model ${QUANT_CLI}/int8/policy.sfb
          --frames ${QUANT_CLI}/frames/frames.npy --tasks ${QUANT_CLI}/frames/task.npy --json ${QUANT_CLI}/compare.json)
set_tests_properties(app.quant.compare PROPERTIES FIXTURES_REQUIRED "quant_frames;quant_model"
  PASS_REGULAR_EXPRESSION "32 frames, greedy agreement [01][.][0-9]+.*primary +16 frames.*secondary +16 frames")
add_test(NAME app.quant.compare_refuses_a_short_task_file
  COMMAND slowfeat quant compare ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights --model ${QUANT_CLI}/int8/policy.sfb
          --frames ${QUANT_CLI}/frames/frames.npy --tasks ${QUANT_CLI}/frames/lengths.npy)
set_tests_properties(app.quant.compare_refuses_a_short_task_file PROPERTIES FIXTURES_REQUIRED "quant_frames;quant_model"
  PASS_REGULAR_EXPRESSION "slowfeat: error: --tasks '[^']*lengths.npy': expected 32 int32 task ids, got 2")
# `slowfeat net forward` on the golden frames, and a bad input that must fail.
add_test(NAME app.net.forward
         COMMAND slowfeat net forward --weights ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights
                 --frames ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/frames.npy --out ${CMAKE_CURRENT_BINARY_DIR}/net_forward_q.npy)
set_tests_properties(app.net.forward PROPERTIES PASS_REGULAR_EXPRESSION "8 frames -> .*8 x 9 Q-values.*8 x 64 hidden")
add_test(NAME app.net.forward_rejects_float_frames
         COMMAND slowfeat net forward --weights ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/weights
                 --frames ${PROJECT_SOURCE_DIR}/tests/data/cnn/compact/q.npy --out ${CMAKE_CURRENT_BINARY_DIR}/net_forward_bad.npy)
set_tests_properties(app.net.forward_rejects_float_frames PROPERTIES WILL_FAIL TRUE)
add_test(NAME app.net.info COMMAND slowfeat net info)
set_tests_properties(app.net.info PROPERTIES PASS_REGULAR_EXPRESSION "parameters +2125865")
# The batched twin behind slowfeat.TwinVecEnv (python/): episodes, workers, autoreset.
slowfeat_test(vec_env_test SOURCES sim/vec_env_test.cpp LIBS host_sim host_net)

# The experiment stages: settings, evaluator and protocol, trainer (resume, refusal, learning).
slowfeat_test(experiment_test
  SOURCES experiment/settings_test.cpp experiment/evaluator_test.cpp experiment/trainer_test.cpp
          experiment/statistics_test.cpp experiment/numeric_faults_test.cpp experiment/run_dir_test.cpp
          experiment/transfer_test.cpp experiment/hidden_moments_test.cpp
  LIBS host_experiment)
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  slowfeat_test(experiment_learning_test SOURCES experiment/learning_test.cpp LIBS host_experiment)
endif()
# `slowfeat train` / `evaluate` from outside: SIGKILL / SIGINT + resume equal an uninterrupted
# run, the protocol's files, a hand-checked scripted result; and every refusal.
add_test(NAME app.train_evaluate_end_to_end
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/train_evaluate_e2e.py
                 $<TARGET_FILE:slowfeat> ${CMAKE_CURRENT_BINARY_DIR}/app_train_e2e)
add_test(NAME app.train_evaluate_refusals
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/cli_refusals.py
                 $<TARGET_FILE:slowfeat> ${CMAKE_CURRENT_BINARY_DIR}/app_train_refusals)
set_tests_properties(app.train_evaluate_end_to_end PROPERTIES TIMEOUT 900)
# tools/results/learning_speed.py (the training episodes to 50 / 80 % success per run and cell)
# on a hand-made run root, and its refusals.
add_test(NAME tools.learning_speed
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/learning_speed_test.py
                 ${PROJECT_SOURCE_DIR}/tools/results ${CMAKE_CURRENT_BINARY_DIR}/tools_learning_speed)
# tools/results/feature_shift.py (the projections' spread on a second task's hidden layer) on
# hand-made data, and its refusals.
add_test(NAME tools.feature_shift
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/feature_shift_test.py
                 ${PROJECT_SOURCE_DIR}/tools/results ${CMAKE_CURRENT_BINARY_DIR}/tools_feature_shift)
# tools/results/feature_spectrum.py (where each feature's variance lies in the source layer's
# spectrum) on a layer of known variances, and its refusals.
add_test(NAME tools.feature_spectrum
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/feature_spectrum_test.py
                 ${PROJECT_SOURCE_DIR}/tools/results ${CMAKE_CURRENT_BINARY_DIR}/tools_feature_spectrum)
# Transfer mode controller (docs/controller.md): determinism, protocol, re-run after SIGINT,
# a changed backbone and bad settings refused.
add_test(NAME app.controller_end_to_end
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/controller_e2e.py $<TARGET_FILE:slowfeat>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/cnn/compact/weights ${CMAKE_CURRENT_BINARY_DIR}/app_controller)
set_tests_properties(app.controller_end_to_end PROPERTIES TIMEOUT 600)
# The whole experiment on a tiny profile: run, invariants, SIGKILL + resume identical,
# frozen parts frozen, refusals.
add_test(NAME app.run_pipeline_end_to_end
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/pipeline_e2e.py $<TARGET_FILE:slowfeat>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/experiment/tiny_profile.json ${CMAKE_CURRENT_BINARY_DIR}/app_pipeline)
set_tests_properties(app.run_pipeline_end_to_end PROPERTIES TIMEOUT 900)
# Failure behaviour (issue 11): determinism across two runs, SIGKILL at random points, numerical
# and resource faults; tests/experiment/*_e2e.py say what each proves.
# (Not in host-asan, a Debug build several times slower: two more tiny pipelines there would
# cost minutes, app.run_pipeline_end_to_end already runs the same stages under the sanitizers,
# and the guarantee is about the Release build that experiments use.)
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  add_test(NAME app.run_deterministic
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/determinism_e2e.py $<TARGET_FILE:slowfeat>
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/experiment/tiny_profile.json ${CMAKE_CURRENT_BINARY_DIR}/app_determinism)
  set_tests_properties(app.run_deterministic PROPERTIES TIMEOUT 900)
endif()
# (Not in host-asan either: 20 kills and restarts of a Debug build take ~10 min there, and
# app.train_evaluate_end_to_end / app.run_pipeline_end_to_end already kill and resume under
# the sanitizers; what this test proves is about files, the same in every build.)
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  add_test(NAME app.train_killed_resumes_untorn
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/kill_resume_e2e.py $<TARGET_FILE:slowfeat>
                   ${CMAKE_CURRENT_BINARY_DIR}/app_kill_resume 20)
  set_tests_properties(app.train_killed_resumes_untorn PROPERTIES TIMEOUT 600)
endif()
add_test(NAME app.numeric_fault_stops_job
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/numeric_fault_e2e.py $<TARGET_FILE:slowfeat>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/experiment/tiny_profile.json ${CMAKE_CURRENT_BINARY_DIR}/app_numeric_fault)
add_test(NAME app.resource_faults
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/resource_faults_e2e.py $<TARGET_FILE:slowfeat>
                 ${CMAKE_CURRENT_BINARY_DIR}/app_resource_faults)
set_tests_properties(app.numeric_fault_stops_job app.resource_faults PROPERTIES TIMEOUT 900)
# The shipped source policy (models/source-primary) as a user meets it: re-evaluated it
# reproduces its recorded results, it is a source for train / collect / render, the named
# profiles transfer from it. (Not in host-asan: the paper network's evaluation and a transfer
# episode take ~15 min in a Debug build; the test is about files and the Release build.)
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  add_test(NAME app.shipped_model
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/shipped_model_e2e.py $<TARGET_FILE:slowfeat>
                   ${PROJECT_SOURCE_DIR}/models/source-primary ${CMAKE_CURRENT_BINARY_DIR}/app_shipped_model)
  set_tests_properties(app.shipped_model PROPERTIES TIMEOUT 900)
endif()

# The threaded code on its own, also run under ThreadSanitizer (preset host-tsan, with
# Dqn.TwoTasks*): the thread pool of a training step and the job runner of `slowfeat run`
# (compiled from its sources so that host-tsan builds no more than these tests need).
slowfeat_test(thread_pool_test SOURCES host_sim/thread_pool_test.cpp LIBS host_net)
slowfeat_test(job_runner_test
  SOURCES experiment/job_runner_test.cpp experiment/job_eta_test.cpp
          ${PROJECT_SOURCE_DIR}/host_sim/src/experiment/job_runner.cpp
          ${PROJECT_SOURCE_DIR}/host_sim/src/experiment/job_eta.cpp
          ${PROJECT_SOURCE_DIR}/host_sim/src/host/progress.cpp
  LIBS host_io firmware_core nlohmann_json::nlohmann_json)

# Fuzz targets of the readers of our formats (docs/fuzzing.md).
add_subdirectory(fuzz)

# int8: kernels, quantisation, arena plan (tests/quant); the int8 policy on the host, its export and
# its comparison with the float policy (tests/deploy).
slowfeat_test(quant_test
  SOURCES quant/kernels_test.cpp deploy/quant_policy_test.cpp deploy/quant_evaluation_test.cpp
  LIBS firmware_core host_deploy slowfeat_alloc_counter)
target_include_directories(quant_test PRIVATE quant)
