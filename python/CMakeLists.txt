# The Python module `slowfeat` (pybind11): the twin as Gymnasium-style environments, the
# feature solvers and the Q-network's forward pass, for numpy users (docs/python.md).
#
# Layout: the package directory ${CMAKE_BINARY_DIR}/python/slowfeat/ holds __init__.py and the
# extension _native*.so, so `PYTHONPATH=build/host/python python3 -c "import slowfeat"`
# imports it and the name never meets the `slowfeat` program (build/host/host_sim/slowfeat).
# `cmake --install` puts the same directory under SLOWFEAT_PYTHON_INSTALL_DIR.
option(SLOWFEAT_PYTHON "Build the Python module (Debian: pybind11-dev, python3-dev)" ON)
if(NOT SLOWFEAT_PYTHON)
  return()
endif()

# Debian's interpreter, which has python3-numpy; not whichever python3 comes first on PATH.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

set(SLOWFEAT_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
# NO_EXTRAS: no LTO or stripping (they only lengthen the link of a module whose work is in
# the static libraries); pybind11 still hides the module's own symbols.
pybind11_add_module(slowfeat_python MODULE NO_EXTRAS
  src/module.cpp
  src/py_json.cpp
  src/bind_twin.cpp
  src/bind_features.cpp
  src/bind_net.cpp
)
set_target_properties(slowfeat_python PROPERTIES OUTPUT_NAME _native LIBRARY_OUTPUT_DIRECTORY ${SLOWFEAT_PYTHON_DIR}/slowfeat)
target_compile_definitions(slowfeat_python PRIVATE SLOWFEAT_VERSION="${PROJECT_VERSION}")
target_link_libraries(slowfeat_python PRIVATE host_sim host_net host_features firmware_core nlohmann_json::nlohmann_json
                      slowfeat_warnings)
# The static libraries' symbols stay inside the module (no clash with other extensions).
target_link_options(slowfeat_python PRIVATE "LINKER:--exclude-libs,ALL")

set(SLOWFEAT_PYTHON_SOURCES __init__.py spaces.py features.py)
foreach(f IN LISTS SLOWFEAT_PYTHON_SOURCES)
  configure_file(slowfeat/${f} ${SLOWFEAT_PYTHON_DIR}/slowfeat/${f} COPYONLY)
endforeach()

# Debian's python3 reads <prefix>/lib/python3.X/dist-packages for prefixes such as /usr/local;
# other Pythons read site-packages. Relative to the install prefix.
if(Python3_SITEARCH MATCHES "dist-packages")
  set(site_dir dist-packages)
else()
  set(site_dir site-packages)
endif()
set(SLOWFEAT_PYTHON_INSTALL_DIR lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${site_dir}
    CACHE STRING "Where `cmake --install` puts the Python package slowfeat (relative to the prefix)")
install(TARGETS slowfeat_python LIBRARY DESTINATION ${SLOWFEAT_PYTHON_INSTALL_DIR}/slowfeat)
list(TRANSFORM SLOWFEAT_PYTHON_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/slowfeat/)
install(FILES ${SLOWFEAT_PYTHON_SOURCES} DESTINATION ${SLOWFEAT_PYTHON_INSTALL_DIR}/slowfeat)

# What a test must add to the environment of /usr/bin/python3 to import a sanitized module
# (host-asan): the interpreter is not instrumented, so the sanitizer runtimes are preloaded;
# CPython does not free all its memory at exit, so leak checking is off.
set(sanitizer_env "")
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=address")
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE asan_lib
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE ubsan_lib
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(sanitizer_env "LD_PRELOAD=${asan_lib}:${ubsan_lib}" "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
endif()
set(SLOWFEAT_PYTHON_SANITIZER_ENV "${sanitizer_env}" CACHE INTERNAL "environment for Python tests of this build")

add_subdirectory(${PROJECT_SOURCE_DIR}/tests/python ${CMAKE_BINARY_DIR}/tests/python)
