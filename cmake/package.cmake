# Install rules and the relocatable CMake package of slowfeat:
#
#   find_package(slowfeat CONFIG REQUIRED)
#   target_link_libraries(app PRIVATE slowfeat::firmware_core)   # + slowfeat::host_sim on the host
#
# A host build installs firmware_core and the host libraries (twin, I/O, network and feature
# helpers), their headers and the `slowfeat` program; a controller build installs
# firmware_core for that target, the opt-in heap trap (slowfeat::heap_trap) and the support of
# the emulated board (slowfeat::board_mps2_an500: startup, semihosting, linker script). The
# package config finds the dependencies through their own package configs and refuses to be
# used by a project that builds for another system or processor. Usage: README.md.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SLOWFEAT_PACKAGE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/slowfeat)

# Consumers compile the headers as C++17 whatever their own default.
target_compile_features(firmware_core PUBLIC cxx_std_17)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/firmware_core/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(CMAKE_CROSSCOMPILING)
  set(slowfeat_package_targets firmware_core firmware_heap_trap board_mps2_an500)
  set(board_dir ${PROJECT_SOURCE_DIR}/firmware_core/targets/mps2_an500)
  install(FILES ${board_dir}/semihosting.h ${board_dir}/stack_guard.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/slowfeat/board/mps2_an500)
  install(FILES ${board_dir}/mps2_an500.ld DESTINATION ${CMAKE_INSTALL_DATADIR}/slowfeat)
else()
  set(slowfeat_package_targets firmware_core host_io host_net host_features host_sim)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/host_sim/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS slowfeat RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

install(TARGETS ${slowfeat_package_targets} EXPORT slowfeat-targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        OBJECTS DESTINATION ${CMAKE_INSTALL_LIBDIR}/slowfeat/objects)
install(EXPORT slowfeat-targets NAMESPACE slowfeat:: FILE slowfeatTargets.cmake DESTINATION ${SLOWFEAT_PACKAGE_DIR})

# The same names inside this build, for projects that add slowfeat as a subdirectory.
foreach(t IN LISTS slowfeat_package_targets)
  get_target_property(name ${t} EXPORT_NAME)
  if(NOT name)
    set(name ${t})
  endif()
  add_library(slowfeat::${name} ALIAS ${t})
endforeach()

# The target this build's code runs on, recorded for the consumer check.
include(${CMAKE_CURRENT_LIST_DIR}/slowfeatTarget.cmake)
slowfeat_describe_target(slowfeat_TARGET COMPILER "${CMAKE_CXX_COMPILER}" FLAGS "${CMAKE_CXX_FLAGS}")
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/slowfeatConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/package/slowfeatConfig.cmake
                              INSTALL_DESTINATION ${SLOWFEAT_PACKAGE_DIR})
# 0.x: a minor version may change the interface. ARCH_INDEPENDENT: the config checks the
# target itself (above); the version file's pointer-size check would reject a 32-bit consumer
# with "(32bit)" before that check could say why.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/package/slowfeatConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/package/slowfeatConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/package/slowfeatConfigVersion.cmake
              ${CMAKE_CURRENT_LIST_DIR}/slowfeatTarget.cmake
        DESTINATION ${SLOWFEAT_PACKAGE_DIR})
