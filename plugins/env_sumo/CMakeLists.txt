# env_sumo: the paper's urban driving scenarios (left_turn, roundabout) on SUMO via libsumo.
find_package(SUMO CONFIG REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
# SUMO's XML parser: the environment holds one Xerces initialisation for the process (sumo_env.cpp).
find_package(XercesC REQUIRED)
find_program(NETCONVERT netconvert REQUIRED)

# Generated data: <build>/share/priorlab/env_sumo/{left_turn,roundabout}.net.xml and the flows
# <scenario>/{train_00..19,test_00..49}.rou.xml, installed to <prefix>/share/priorlab/env_sumo.
# The plugin finds them relative to its own library (lib/priorlab/plugins -> share/priorlab);
# PRIORLAB_ENV_SUMO_DATA_DIR serves code linked statically (the tests); config key data_dir
# overrides both.
set(ENV_SUMO_DATA_DIR ${PRIORLAB_SHARE_DIR}/env_sumo)

# The flow generator shares the scenario definitions with the environment.
add_library(priorlab_env_sumo_scenarios STATIC scenario.cpp flows.cpp)
target_include_directories(priorlab_env_sumo_scenarios PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(priorlab_env_sumo_scenarios PROPERTIES CXX_VISIBILITY_PRESET hidden)
target_link_libraries(priorlab_env_sumo_scenarios PUBLIC priorlab_abi priorlab_geometry)
add_executable(env_sumo_make_flows tools/make_flows.cpp)
target_link_libraries(env_sumo_make_flows PRIVATE priorlab_env_sumo_scenarios)

set(ENV_SUMO_DATA_FILES)
foreach(scenario left_turn roundabout)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/networks/${scenario})
  # The roundabout's inner-lane exits get the reference network's right of way (see the script).
  set(post_process)
  set(post_depends)
  if(scenario STREQUAL "roundabout")
    set(post_script ${CMAKE_CURRENT_SOURCE_DIR}/networks/reference_junctions.cmake)
    set(post_process COMMAND ${CMAKE_COMMAND} -DNET=${ENV_SUMO_DATA_DIR}/${scenario}.net.xml -P ${post_script})
    set(post_depends ${post_script})
  endif()
  add_custom_command(
    OUTPUT ${ENV_SUMO_DATA_DIR}/${scenario}.net.xml
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ENV_SUMO_DATA_DIR}
    COMMAND ${CMAKE_COMMAND} -E env SUMO_HOME=/usr/share/sumo
            ${NETCONVERT} --node-files ${src}.nod.xml --edge-files ${src}.edg.xml
            --connection-files ${src}.con.xml --output-file ${ENV_SUMO_DATA_DIR}/${scenario}.net.xml
            --offset.disable-normalization true --no-turnarounds true
            --junctions.corner-detail 5 --no-warnings true --xml-validation never
    ${post_process}
    DEPENDS ${src}.nod.xml ${src}.edg.xml ${src}.con.xml ${post_depends}
    COMMENT "netconvert ${scenario}.net.xml"
    VERBATIM)
  add_custom_command(
    OUTPUT ${ENV_SUMO_DATA_DIR}/${scenario}/train_00.rou.xml
    COMMAND env_sumo_make_flows ${ENV_SUMO_DATA_DIR} ${scenario}
    DEPENDS env_sumo_make_flows
    COMMENT "traffic flows for ${scenario}"
    VERBATIM)
  list(APPEND ENV_SUMO_DATA_FILES ${ENV_SUMO_DATA_DIR}/${scenario}.net.xml
       ${ENV_SUMO_DATA_DIR}/${scenario}/train_00.rou.xml)
endforeach()
add_custom_target(priorlab_env_sumo_data DEPENDS ${ENV_SUMO_DATA_FILES})

priorlab_add_plugin_core(priorlab_env_sumo_core
  SOURCES sumo_env.cpp traffic.cpp top_view.cpp bev.cpp judge.cpp
  LIBS priorlab_env_sumo_scenarios priorlab_geometry SUMO::libsumocpp XercesC::XercesC ${OpenCV_LIBS})
target_include_directories(priorlab_env_sumo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                         ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(priorlab_env_sumo_core PRIVATE
  PRIORLAB_ENV_SUMO_DATA_DIR="${ENV_SUMO_DATA_DIR}")
add_dependencies(priorlab_env_sumo_core priorlab_env_sumo_data)

priorlab_add_plugin(env_sumo SOURCES plugin.cpp LIBS priorlab_env_sumo_core)

# A small tool for people: timing loop and PNG frames (not needed by the host).
find_package(OpenCV QUIET COMPONENTS imgcodecs)
if(OpenCV_imgcodecs_FOUND OR TARGET opencv_imgcodecs)
  add_executable(env_sumo_tool tools/env_sumo_tool.cpp)
  target_link_libraries(env_sumo_tool PRIVATE priorlab_env_sumo_core opencv_imgcodecs)
endif()
