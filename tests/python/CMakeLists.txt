# The Python package's tests, run by ctest with Debian's interpreter and the build tree's package.
add_executable(env_trace env_trace.cpp)
target_link_libraries(env_trace PRIVATE priorlab_core)
foreach(t env files gymnasium)
  add_test(NAME Python.${t} COMMAND ${PRIORLAB_PYTHON_EXECUTABLE} -m unittest -v test_${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(Python.${t} PROPERTIES LABELS "unit;python" TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${PRIORLAB_PYTHON_DIR};PRIORLAB_PLUGIN_PATH=;PRIORLAB_EXE=$<TARGET_FILE:priorlab>;PRIORLAB_ENV_TRACE=$<TARGET_FILE:env_trace>;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1;${PRIORLAB_SANITIZER_PRELOAD}")
endforeach()
