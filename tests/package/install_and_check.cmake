# CTest fixture (cmake -P): installs BUILD_DIR into a fresh PREFIX and checks that the package
# is complete and relocatable: no installed CMake file may name the source or build tree.
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX}
                RESULT_VARIABLE status OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "cmake --install ${BUILD_DIR} failed:\n${output}")
endif()

foreach(f lib/cmake/slowfeat/slowfeatConfig.cmake lib/cmake/slowfeat/slowfeatConfigVersion.cmake
          lib/cmake/slowfeat/slowfeatTargets.cmake lib/libfirmware_core.a include/slowfeat/core/status.h
          include/slowfeat/features/incsfa.h include/slowfeat/nn/cnn.h)
  if(NOT EXISTS ${PREFIX}/${f})
    message(FATAL_ERROR "the install lacks ${f}")
  endif()
endforeach()

file(GLOB_RECURSE cmake_files ${PREFIX}/*.cmake)
foreach(f IN LISTS cmake_files)
  file(READ ${f} text)
  foreach(tree ${SOURCE_DIR} ${BUILD_DIR})
    string(FIND "${text}" "${tree}" at)
    if(at GREATER_EQUAL 0)
      message(FATAL_ERROR "${f} names ${tree}: the package would not work once moved or once the tree is gone")
    endif()
  endforeach()
endforeach()
list(LENGTH cmake_files n)
message("package.install: ${PREFIX} (${n} CMake files, relocatable)")
