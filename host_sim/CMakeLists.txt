# host_sim: the planar UR10 twin, host I/O and the `slowfeat` experiment program.
add_library(host_io STATIC
  src/io/files.cpp
  src/io/npy.cpp
)
target_include_directories(host_io PUBLIC include)
target_link_libraries(host_io PRIVATE slowfeat_warnings)

# Host side of the network: the worker threads of a training step and the PyTorch (.npy) interchange.
add_library(host_net STATIC
  src/net/net_io.cpp
  src/net/thread_pool.cpp
)
target_include_directories(host_net PUBLIC include)
target_link_libraries(host_net PUBLIC firmware_core host_io Threads::Threads PRIVATE slowfeat_warnings)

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

# The planar UR10 twin: kinematics, Box2D world, libccd geometry, tasks, rasterizer, configs, env.
add_library(host_sim STATIC
  src/sim/ur10_kinematics.cpp
  src/sim/task.cpp
  src/sim/geometry.cpp
  src/sim/config.cpp
  src/sim/config_sampler.cpp
  src/sim/world.cpp
  src/sim/rasterizer.cpp
  src/sim/env.cpp
  src/io/png.cpp
  src/io/gif.cpp
  src/io/episode_writer.cpp
)
target_include_directories(host_sim PUBLIC include)
target_link_libraries(host_sim PUBLIC firmware_core host_io box2d::box2d nlohmann_json::nlohmann_json
                      PRIVATE ccd PNG::PNG slowfeat_warnings)
target_link_libraries(slowfeat PRIVATE host_sim)
target_sources(slowfeat PRIVATE app/cmd_render.cpp app/cmd_rollout.cpp)

# The int8 policy on the host: run-directory resolution, calibration, quantisation, model files,
# the C++ export, batched int8/float forwards, recorded frames (slowfeat export / quant).
add_library(host_quant STATIC
  src/quant/frame_recorder.cpp
  src/quant/quant_codegen.cpp
  src/quant/quant_policy.cpp
)
target_include_directories(host_quant PUBLIC include)
target_link_libraries(host_quant PUBLIC host_net host_sim nlohmann_json::nlohmann_json PRIVATE slowfeat_warnings)
target_sources(slowfeat PRIVATE app/cmd_export.cpp app/cmd_quant.cpp)
target_link_libraries(slowfeat PRIVATE host_quant)
