# The Python module's tests (unittest, Debian's /usr/bin/python3), one CTest test per file,
# importing slowfeat from the build tree (python/CMakeLists.txt adds this directory).
set(python_env
    PYTHONPATH=${SLOWFEAT_PYTHON_DIR}:${CMAKE_CURRENT_SOURCE_DIR}
    SLOWFEAT_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    SLOWFEAT_CLI=$<TARGET_FILE:slowfeat>
    SLOWFEAT_TEST_SCRATCH=${CMAKE_CURRENT_BINARY_DIR}/scratch
    PYTHONDONTWRITEBYTECODE=1)
# Under AddressSanitizer the interpreter itself is not instrumented: the runtime must be loaded
# first. Python never frees some of its memory at exit, so leak checking stays off here.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=address")
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE asan_lib OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE ubsan_lib OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND python_env "LD_PRELOAD=${asan_lib}:${ubsan_lib}" "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
endif()

foreach(name twin features net)
  add_test(NAME python.${name} COMMAND ${Python3_EXECUTABLE} -m unittest -v test_${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${python_env}")
endforeach()
