# The Python module's tests (unittest, Debian's /usr/bin/python3), one CTest test per file,
# importing slowfeat from the build tree (python/CMakeLists.txt adds this directory).
set(python_env
    PYTHONPATH=${SLOWFEAT_PYTHON_DIR}:${CMAKE_CURRENT_SOURCE_DIR}
    SLOWFEAT_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    SLOWFEAT_CLI=$<TARGET_FILE:slowfeat>
    SLOWFEAT_TEST_SCRATCH=${CMAKE_CURRENT_BINARY_DIR}/scratch
    PYTHONDONTWRITEBYTECODE=1
    ${SLOWFEAT_PYTHON_SANITIZER_ENV})

foreach(name twin features net)
  add_test(NAME python.${name} COMMAND ${Python3_EXECUTABLE} -m unittest -v test_${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${python_env}")
endforeach()

# The example stays runnable.
add_test(NAME python.example_random_agent
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/examples/random_agent.py --episodes 1 --envs 2)
set_tests_properties(python.example_random_agent PROPERTIES ENVIRONMENT "${python_env}"
                     PASS_REGULAR_EXPRESSION "episode 0: [0-9]+ steps, return .*TwinVecEnv\\(2\\): 200 steps")
