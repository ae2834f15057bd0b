# One folder per plugin family; each builds one shared library (see cmake/priorlab.cmake).
add_subdirectory(env_classic)
add_subdirectory(agents_basic)
if(PRIORLAB_WITH_TORCH)
  add_subdirectory(torch_common)
endif()
if(PRIORLAB_WITH_SUMO AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/env_sumo/CMakeLists.txt)
  add_subdirectory(env_sumo)
endif()
