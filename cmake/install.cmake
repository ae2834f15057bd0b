# The installed SDK: `cmake --install build --prefix P` gives
#   P/bin/priorlab                      the host (finds the rest relative to itself)
#   P/lib/priorlab/plugins/*.so         the plugins
#   P/share/priorlab/                   scenario data (env_sumo/), schemas/, paper_results.json, paper_site.json
#   P/include/priorlab/                 the plugin ABI, component interfaces, demo_file.h,
#                                       user_error.h, torch/ (the shared networks, for torch plugins)
#   P/lib/cmake/priorlab/               find_package(priorlab): priorlab::sdk, priorlab::demo_io,
#                                       priorlab::torch and priorlab_add_plugin()
include(CMakePackageConfigHelpers)
install(TARGETS priorlab RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/framework/include/priorlab DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PRIORLAB_SHARE_DIR}/ DESTINATION ${PRIORLAB_INSTALL_SHARE_DIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/schemas/ DESTINATION ${PRIORLAB_INSTALL_SHARE_DIR}/schemas)

set(priorlab_exported priorlab_abi priorlab_geometry priorlab_demo_io)
if(PRIORLAB_WITH_TORCH)
  list(APPEND priorlab_exported priorlab_torch_common)
endif()
install(TARGETS ${priorlab_exported} EXPORT priorlabTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}/priorlab
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT priorlabTargets NAMESPACE priorlab:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/priorlab)
set(PRIORLAB_PACKAGE_WITH_TORCH ${PRIORLAB_WITH_TORCH})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/priorlabConfig.cmake.in
  ${CMAKE_BINARY_DIR}/priorlabConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/priorlab
  PATH_VARS CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/priorlabConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/priorlabConfig.cmake ${CMAKE_BINARY_DIR}/priorlabConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/priorlab)
