# demonstrators: scripted driving experts (through the keyboard model), a keyboard window for
# people, and a pendulum expert. The plugin itself needs no SUMO: it reads only the Scene.
find_package(OpenCV REQUIRED COMPONENTS core imgproc highgui)

priorlab_add_plugin_core(priorlab_demonstrators_core
  SOURCES keyboard_driver.cpp geometry.cpp driving.cpp left_turn.cpp roundabout.cpp
          pendulum_swing_up.cpp keyboard_demonstrator.cpp catalog.cpp
  LIBS priorlab_geometry ${OpenCV_LIBS})
target_include_directories(priorlab_demonstrators_core PUBLIC ${OpenCV_INCLUDE_DIRS})

priorlab_add_plugin(demonstrators SOURCES plugin.cpp LIBS priorlab_demonstrators_core)

# Success rates and durations over every flow without the host (docs/demonstrators.md).
if(PRIORLAB_WITH_SUMO AND EXISTS ${PROJECT_SOURCE_DIR}/plugins/env_sumo/CMakeLists.txt)
  add_executable(demonstrators_eval tools/demonstrators_eval.cpp)
  target_link_libraries(demonstrators_eval PRIVATE priorlab_demonstrators_core priorlab_env_sumo_core
                                                   priorlab_env_classic_core)
endif()
