# Fuzz targets for the readers of our formats (docs/fuzzing.md): blobs (projections, models,
# learner checkpoints), .npy arrays and configuration JSON. Seed corpora under corpus/ are
# written by fuzz_seeds (tools/fuzz/make_seeds.sh).
#
# With SLOWFEAT_FUZZ (preset host-fuzz, clang-14): libFuzzer binaries, and CTest runs each for
# SLOWFEAT_FUZZ_SECONDS starting from the committed corpus (new inputs go to the build tree).
# Otherwise: the same targets linked with replay_main.cpp; CTest replays the corpus once.
option(SLOWFEAT_FUZZ "Build the fuzz targets as libFuzzer binaries (clang; preset host-fuzz)" OFF)
set(FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set(HS ${PROJECT_SOURCE_DIR}/host_sim)

function(slowfeat_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} slowfeat_warnings)
  if(SLOWFEAT_FUZZ)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set(scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus-${name})
    file(MAKE_DIRECTORY ${scratch})
    add_test(NAME fuzz.${name}
             COMMAND ${name} -max_total_time=${SLOWFEAT_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
                     -print_final_stats=1 ${scratch} ${FUZZ_CORPUS}/${name})
    set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 300
                         ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1")
    add_dependencies(fuzz_targets ${name})
  else()
    target_sources(${name} PRIVATE replay_main.cpp)
    target_link_libraries(${name} PRIVATE host_io)
    add_test(NAME fuzz.${name}.replay_corpus COMMAND ${name} ${FUZZ_CORPUS}/${name})
    set_tests_properties(fuzz.${name}.replay_corpus PROPERTIES PASS_REGULAR_EXPRESSION "replayed [1-9][0-9]* inputs")
  endif()
endfunction()

if(SLOWFEAT_FUZZ)
  set(SLOWFEAT_FUZZ_SECONDS 25 CACHE STRING "seconds each fuzz target runs under CTest")
  add_custom_target(fuzz_targets)
endif()

slowfeat_fuzz_target(fuzz_blob SOURCES fuzz_blob.cpp LIBS firmware_core host_features host_net)
slowfeat_fuzz_target(fuzz_npy SOURCES fuzz_npy.cpp LIBS host_io)
# The settings readers and the tables of the two configurations, without the rest of the
# experiment library (the fuzz build compiles only what its targets use).
slowfeat_fuzz_target(fuzz_settings
  SOURCES fuzz_settings.cpp ${HS}/src/experiment/settings.cpp ${HS}/src/experiment/train_config.cpp
          ${HS}/src/experiment/profile.cpp ${HS}/src/sim/task.cpp
  LIBS firmware_core nlohmann_json::nlohmann_json)
target_include_directories(fuzz_settings PRIVATE ${HS}/include)

# Writes the seed corpora (tools/fuzz/make_seeds.sh commits them).
if(NOT SLOWFEAT_FUZZ)
  add_executable(fuzz_seeds make_seeds.cpp)
  target_link_libraries(fuzz_seeds PRIVATE host_features host_net host_experiment slowfeat_warnings)
endif()
