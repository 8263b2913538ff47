# host_sim: the planar UR10 twin, host I/O and the `slowfeat` experiment program.
add_library(host_io STATIC
  src/host/files.cpp
  src/host/npy.cpp
)
target_include_directories(host_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(host_io PUBLIC firmware_core PRIVATE $<BUILD_INTERFACE:slowfeat_warnings>)

# Host side of the network: the worker threads of a training step and the PyTorch (.npy) interchange.
add_library(host_net STATIC
  src/host/net_io.cpp
  src/host/thread_pool.cpp
)
target_include_directories(host_net PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(host_net PUBLIC firmware_core host_io Threads::Threads PRIVATE $<BUILD_INTERFACE:slowfeat_warnings>)

configure_file(app/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/slowfeat_version.h @ONLY)

# One file per subcommand; main.cpp wires them (see app/commands.h).
add_executable(slowfeat
  app/main.cpp
  app/cmd_info.cpp
  app/cmd_selftest.cpp
  app/cmd_features.cpp
  app/cmd_net.cpp
)
target_include_directories(slowfeat PRIVATE app ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(slowfeat PRIVATE host_io firmware_core firmware_selftest CLI11::CLI11 slowfeat_warnings)
target_link_libraries(slowfeat PRIVATE host_net)

# The planar UR10 twin: kinematics, exact tip motion, Box2D distractors, libccd geometry, tasks, rasterizer, configs, env.
add_library(host_sim STATIC
  src/sim/ur10_kinematics.cpp
  src/sim/task.cpp
  src/sim/geometry.cpp
  src/sim/config.cpp
  src/sim/config_json.cpp
  src/sim/config_sampler.cpp
  src/sim/tip_motion.cpp
  src/sim/world.cpp
  src/sim/rasterizer.cpp
  src/sim/env.cpp
  src/host/png.cpp
  src/host/gif.cpp
  src/sim/episode_writer.cpp
  src/sim/config_files.cpp
)
target_include_directories(host_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(host_sim PUBLIC firmware_core host_io box2d::box2d nlohmann_json::nlohmann_json
                      PRIVATE ccd PNG::PNG $<BUILD_INTERFACE:slowfeat_warnings>)
target_link_libraries(slowfeat PRIVATE host_sim)
target_sources(slowfeat PRIVATE app/cmd_render.cpp app/cmd_rollout.cpp)

# Shared by the `slowfeat` program and the Python module (python/), so both compute the same
# bits: the feature fits and projection files, batched forward passes, and the episode
# schedule and batched stepping of environments (VecEnv, behind slowfeat.TwinVecEnv).
add_library(host_features STATIC src/host/feature_fit.cpp)
target_include_directories(host_features PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(host_features PUBLIC firmware_core host_io PRIVATE $<BUILD_INTERFACE:slowfeat_warnings>)
target_link_libraries(slowfeat PRIVATE host_features)
target_sources(host_net PRIVATE src/host/net_forward.cpp)
target_sources(host_sim PRIVATE src/sim/episode_source.cpp src/sim/vec_env.cpp)

# The code revision every run directory records (re-read at every build, rewritten only when
# it changes).
add_custom_target(slowfeat_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/slowfeat_git.h
          -P ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/slowfeat_git.h
  COMMENT "" VERBATIM)

# The experiment stages (SPEC sections 3-6): settings, run directory, trainer, evaluator,
# protocol. The CLI's cmd_*.cpp only parse and print around these.
add_library(host_experiment STATIC
  src/experiment/settings.cpp
  src/experiment/train_config.cpp
  src/experiment/seeds.cpp
  src/experiment/run_dir.cpp
  src/experiment/policy.cpp
  src/experiment/evaluator.cpp
  src/experiment/episode_player.cpp
  src/experiment/protocol.cpp
  src/experiment/reference_evaluation.cpp
  src/experiment/trainer.cpp
  src/experiment/features_stage.cpp
  src/experiment/training_episodes.cpp
  src/experiment/numeric_faults.cpp
  src/experiment/source_features.cpp
  src/experiment/transfer.cpp
  src/experiment/hidden_moments.cpp
  src/experiment/collect.cpp
  src/experiment/profile.cpp
  src/experiment/plan.cpp
  src/experiment/job_runner.cpp
  src/experiment/job_eta.cpp
  src/experiment/statistics.cpp
  src/experiment/analysis.cpp
  src/experiment/report.cpp
  src/host/progress.cpp
)
add_dependencies(host_experiment slowfeat_git_revision)
target_include_directories(host_experiment PUBLIC include PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(host_experiment PRIVATE SLOWFEAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(host_experiment PUBLIC host_sim host_net host_io host_features nlohmann_json::nlohmann_json
                      PRIVATE slowfeat_warnings)
target_link_libraries(slowfeat PRIVATE host_experiment)
target_sources(slowfeat PRIVATE app/cmd_train.cpp app/cmd_evaluate.cpp app/cmd_collect.cpp app/cmd_run.cpp
               app/cmd_plan.cpp app/cmd_analyze.cpp app/cmd_report.cpp app/profile_options.cpp app/signals.cpp)

# The int8 policy on the host: run-directory resolution, calibration, quantisation, model files,
# the C++ export, batched int8/float forwards, recorded frames (slowfeat export / quant).
add_library(host_deploy STATIC
  src/deploy/frame_recorder.cpp
  src/deploy/quant_codegen.cpp
  src/deploy/quant_export.cpp
  src/deploy/quant_evaluation.cpp
  src/deploy/quant_policy.cpp
)
target_include_directories(host_deploy PUBLIC include)
target_link_libraries(host_deploy PUBLIC host_net host_sim host_experiment nlohmann_json::nlohmann_json PRIVATE slowfeat_warnings)
target_sources(slowfeat PRIVATE app/cmd_export.cpp app/cmd_quant.cpp)
target_link_libraries(slowfeat PRIVATE host_deploy)

# Transfer mode `controller` (the board's learner on the host) and the hardware-in-the-loop run
# (the twin on the host driving the controller image under QEMU): docs/controller.md.
add_library(host_controller STATIC
  src/controller/controller_run.cpp
  src/controller/hil.cpp
)
target_include_directories(host_controller PUBLIC include)
target_link_libraries(host_controller PUBLIC host_deploy host_experiment nlohmann_json::nlohmann_json PRIVATE slowfeat_warnings)
target_link_libraries(slowfeat PRIVATE host_controller)
target_sources(slowfeat PRIVATE app/cmd_hil.cpp)
