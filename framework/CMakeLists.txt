find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)

# The headers a plugin includes: the ABI and the component interfaces. Header-only and light.
add_library(priorlab_abi INTERFACE)
target_include_directories(priorlab_abi INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(priorlab_abi INTERFACE nlohmann_json::nlohmann_json Boost::headers)
set_target_properties(priorlab_abi PROPERTIES EXPORT_NAME sdk)

# Plane geometry on Eigen (include/priorlab/geometry.h) for driving plugins: priorlab::geometry.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(priorlab_geometry INTERFACE)
target_link_libraries(priorlab_geometry INTERFACE priorlab_abi Eigen3::Eigen)
set_target_properties(priorlab_geometry PROPERTIES EXPORT_NAME geometry)

add_custom_target(priorlab_plugins)

# The host library: everything the executable does, so that tests can call it directly.
# The manifest and results-site layout schemas are compiled in, so the host needs no data files
# at run time to check them.
set(PRIORLAB_MANIFEST_SCHEMA ${PROJECT_SOURCE_DIR}/schemas/manifest.schema.json)
set(PRIORLAB_SITE_LAYOUT_SCHEMA ${PROJECT_SOURCE_DIR}/schemas/site_layout.schema.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PRIORLAB_MANIFEST_SCHEMA}
                                                              ${PRIORLAB_SITE_LAYOUT_SCHEMA})
file(READ ${PRIORLAB_MANIFEST_SCHEMA} PRIORLAB_MANIFEST_SCHEMA_TEXT)
file(READ ${PRIORLAB_SITE_LAYOUT_SCHEMA} PRIORLAB_SITE_LAYOUT_SCHEMA_TEXT)
configure_file(src/core/schemas_embedded.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/schemas_embedded.cpp @ONLY)
# The bridge to Optuna of a manifest's sweep.search, run as `python3 -c TEXT` (search/search.h).
set(PRIORLAB_OPTUNA_BRIDGE ${CMAKE_CURRENT_SOURCE_DIR}/src/search/optuna_bridge.py)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PRIORLAB_OPTUNA_BRIDGE})
file(READ ${PRIORLAB_OPTUNA_BRIDGE} PRIORLAB_OPTUNA_BRIDGE_TEXT)
configure_file(src/search/search_embedded.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/search_embedded.cpp @ONLY)

# Demonstration files (HDF5), also linked into plugins that read them (priors, GAIL).
# Its header is public (include/priorlab/demo_file.h); HDF5's headers stay its own.
add_library(priorlab_demo_io STATIC src/records/demo_file.cpp)
target_include_directories(priorlab_demo_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${HDF5_INCLUDE_DIRS})
target_link_libraries(priorlab_demo_io PUBLIC priorlab_abi PRIVATE ${HDF5_LIBRARIES})
target_compile_definitions(priorlab_demo_io PRIVATE ${HDF5_DEFINITIONS})
set_target_properties(priorlab_demo_io PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                                                  EXPORT_NAME demo_io)

# Pictures (frames.cpp: env render, the eval stage's videos).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
# SHA-256 (sha256.cpp: ledger hashes, checksums of checkpoints) from libcrypto.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# The ledger keeps every test episode's dynamics gzip-compressed (ledger.cpp).
find_package(ZLIB REQUIRED)
add_library(priorlab_core STATIC
  ${CMAKE_CURRENT_BINARY_DIR}/schemas_embedded.cpp ${CMAKE_CURRENT_BINARY_DIR}/search_embedded.cpp
  # core/: JSON, schemas, the plugin registry, hashes, the CPU kernels mode, reference docs.
  src/core/json_util.cpp src/core/plugin_registry.cpp src/core/schema.cpp src/core/sha256.cpp src/core/kernels.cpp
  src/core/docs.cpp
  # experiment/: manifests (extends, --set, validation) and the stage plan they expand into.
  src/experiment/manifest.cpp src/experiment/plan.cpp
  # stages/: what one stage does in its own process (demos, prior, train, eval).
  src/stages/stage.cpp src/stages/stage_demos.cpp src/stages/stage_prior.cpp src/stages/stage_train.cpp
  src/stages/stage_eval.cpp src/stages/demos.cpp src/stages/episodes.cpp src/stages/frames.cpp
  src/stages/scene_trace.cpp
  # execution/: running a plan (processes, Slurm, folder locks, progress lines).
  src/execution/runner.cpp src/execution/slurm.cpp src/execution/process.cpp src/execution/folder_lock.cpp
  src/execution/progress.cpp
  # records/: run folders, checksums and the results ledger.
  src/records/records.cpp src/records/checksums.cpp src/records/ledger.cpp
  # reporting/: tables, figures and the results site.
  src/reporting/report.cpp src/reporting/plots.cpp src/reporting/site_layout.cpp
  src/reporting/site_compute.cpp src/reporting/site_render.cpp src/reporting/report_site.cpp
  # search/: a manifest's sweep.search, trials asked of Optuna.
  src/search/search.cpp
  # bench/: `priorlab bench`'s measurements.
  src/bench/bench.cpp
)
target_include_directories(priorlab_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                ${CMAKE_CURRENT_SOURCE_DIR}/src
                                                ${HDF5_INCLUDE_DIRS})
target_include_directories(priorlab_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(priorlab_core PRIVATE ${OpenCV_LIBS} OpenSSL::Crypto ZLIB::ZLIB priorlab_geometry)
target_link_libraries(priorlab_core PUBLIC priorlab_abi priorlab_demo_io Boost::filesystem ${HDF5_LIBRARIES}
                                            Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(priorlab_core PUBLIC
  PRIORLAB_VERSION="${PROJECT_VERSION}"
  PRIORLAB_BUILD_PLUGIN_DIR="${PRIORLAB_PLUGIN_DIR}"
  PRIORLAB_INSTALL_PLUGIN_DIR="${PRIORLAB_INSTALL_PLUGIN_DIR}"
  PRIORLAB_INSTALL_SHARE_DIR="${PRIORLAB_INSTALL_SHARE_DIR}"
  PRIORLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ${HDF5_DEFINITIONS})

add_executable(priorlab src/cli/main.cpp src/cli/render.cpp
  src/cli/cli.cpp src/cli/plugins_command.cpp src/cli/validate_command.cpp src/cli/plan_command.cpp
  src/cli/run_command.cpp src/cli/ledger_command.cpp src/cli/report_command.cpp src/cli/bench_command.cpp
  src/cli/env_command.cpp src/cli/demos_command.cpp src/cli/docs_command.cpp src/cli/stage_command.cpp)
target_link_libraries(priorlab PRIVATE priorlab_core CLI11::CLI11 ${OpenCV_LIBS})
target_include_directories(priorlab PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(priorlab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_dependencies(priorlab priorlab_plugins)
