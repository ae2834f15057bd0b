add_subdirectory(test_plugins)
if(PRIORLAB_WITH_TORCH)
  add_subdirectory(torch_common)
endif()

priorlab_add_test(test_framework
  SOURCES test_json_util.cpp test_schema.cpp test_plugin_registry.cpp test_manifest.cpp
          test_plan.cpp test_parameters.cpp test_report.cpp test_demo_file.cpp test_docs.cpp test_geometry.cpp
          test_fuzz.cpp
  LIBS priorlab_core priorlab_geometry)
add_dependencies(test_framework priorlab_test_plugins priorlab_plugins)

# End-to-end: the priorlab executable as a user runs it (processes, signals, files).
priorlab_add_test(test_runner SOURCES test_runner.cpp LIBS priorlab_core)
add_dependencies(test_runner priorlab priorlab_test_plugins priorlab_plugins)
target_compile_definitions(test_runner PRIVATE PRIORLAB_EXE="$<TARGET_FILE:priorlab>")

# Stop signals counted on their own thread (a binary of its own: the count stays raised).
priorlab_add_test(test_stop_signals SOURCES test_stop_signals.cpp LIBS priorlab_core)

# Adaptive search (sweep.search) with the real Optuna: trials, workers, kills, failures.
priorlab_add_test(test_search SOURCES test_search.cpp LIBS priorlab_core)
add_dependencies(test_search priorlab priorlab_test_plugins priorlab_plugins)
target_compile_definitions(test_search PRIVATE PRIORLAB_EXE="$<TARGET_FILE:priorlab>")

# Hostile strings in every field of a manifest and a ledger record (docs/security.md): refused in one line
# or inert through validate, plan, run, ledger add, report and Slurm scripts; nothing runs.
priorlab_add_test(test_hostile SOURCES test_hostile.cpp LIBS priorlab_core)
add_dependencies(test_hostile priorlab priorlab_plugins)
target_compile_definitions(test_hostile PRIVATE PRIORLAB_EXE="$<TARGET_FILE:priorlab>")

# The Slurm backend against a real local cluster (skipped, exit 77, without root or slurm).
add_test(NAME SlurmBackend.PerRunDependenciesSettingsAndStatus
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm_backend.sh $<TARGET_FILE:priorlab> ${PRIORLAB_TEST_PLUGIN_DIR})
set_tests_properties(SlurmBackend.PerRunDependenciesSettingsAndStatus PROPERTIES
  LABELS "unit;slurm" SKIP_RETURN_CODE 77 TIMEOUT 300 RESOURCE_LOCK slurm
  ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1")

# A train job past its time limit checkpoints, requeues itself and finishes (slow: minutes).
add_test(NAME SlurmBackend.ATimeLimitedTrainJobRequeuesAndFinishes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm_requeue.sh $<TARGET_FILE:priorlab> ${PRIORLAB_TEST_PLUGIN_DIR})
set_tests_properties(SlurmBackend.ATimeLimitedTrainJobRequeuesAndFinishes PROPERTIES
  LABELS "slow;slurm" SKIP_RETURN_CODE 77 TIMEOUT 900 RESOURCE_LOCK slurm
  ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1")

# Every paper manifest at a tiny budget, the ledger and the results site (slow: about 30 min).
add_test(NAME PaperManifests.TinyBudgetEndToEndWithTheResultsSite
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/paper_smoke.sh $<TARGET_FILE:priorlab> ${PROJECT_SOURCE_DIR})
set_tests_properties(PaperManifests.TinyBudgetEndToEndWithTheResultsSite PROPERTIES
  LABELS "slow" TIMEOUT 5400
  ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1")

# The golden runs: every agent kind byte-identical to the committed outputs (a refactor's proof
# that nothing changed), and each run rendered through `env render --policy agent:RUN`.
add_test(NAME Golden.EveryAgentKindByteIdenticalAndRendered
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/golden/golden.sh $<TARGET_FILE:priorlab> ${PROJECT_SOURCE_DIR})
set_tests_properties(Golden.EveryAgentKindByteIdenticalAndRendered PROPERTIES
  LABELS "unit" SKIP_RETURN_CODE 77 TIMEOUT 900
  ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1")

# A full disk in the middle of a run and a read-only output folder (skipped, exit 77, without root
# to mount the small tmpfs it needs).
add_test(NAME Faults.AFullDiskOrAReadOnlyFolderLosesNothing
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/faults/full_disk.sh $<TARGET_FILE:priorlab> ${PRIORLAB_TEST_PLUGIN_DIR})
set_tests_properties(Faults.AFullDiskOrAReadOnlyFolderLosesNothing PROPERTIES
  LABELS "unit" SKIP_RETURN_CODE 77 TIMEOUT 300
  ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1")

# I/O fault injection (faults/io_faults.py): a preloaded library makes the Nth write-like call of
# a run fail. The default suite takes a sample of N; label slow runs every N.
enable_language(C)
add_library(priorlab_inject_io_faults MODULE faults/inject_io_faults.c)
target_link_libraries(priorlab_inject_io_faults PRIVATE ${CMAKE_DL_LIBS})
set_target_properties(priorlab_inject_io_faults PROPERTIES PREFIX "lib" C_STANDARD 11)
foreach(mode sample every)
  if(mode STREQUAL "sample")
    set(name Faults.EveryWritePointFailsInOneLineAndResumesIdentical.Sample)
    set(labels "unit")
    set(timeout 1500)
  else()
    set(name Faults.EveryWritePointFailsInOneLineAndResumesIdentical)
    set(labels "slow")
    set(timeout 14400)
  endif()
  add_test(NAME ${name}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/faults/io_faults.py $<TARGET_FILE:priorlab>
                   $<TARGET_FILE:priorlab_inject_io_faults> ${CMAKE_CURRENT_SOURCE_DIR}/faults/every_write.json ${mode}
                   --jobs 2)
  set_tests_properties(${name} PROPERTIES LABELS "${labels}" TIMEOUT ${timeout}
    ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1;OMP_NUM_THREADS=1")
endforeach()

# The fair update reference (tools/bench_update_reference.py) in each of its quick configurations
# and priorlab's own bench beside it, two updates each (label bench: a timing tool, not a test of
# speed; skipped without Debian's python3-torch).
add_test(NAME Bench.UpdateReferenceRunsEveryConfigurationAndOurs
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/bench_update_reference.py --updates 2 --quick
                 --priorlab $<TARGET_FILE:priorlab> --json)
set_tests_properties(Bench.UpdateReferenceRunsEveryConfigurationAndOurs PROPERTIES
  LABELS "bench" TIMEOUT 900
  PASS_REGULAR_EXPRESSION "\"ratio_to_reference\""
  ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1")
# The same on the AVX2 class's kernels (--kernels portable): the AVX-512 values ruled out.
add_test(NAME Bench.UpdateReferenceOnPortableKernels
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/bench_update_reference.py --updates 2 --quick
                 --kernels portable --priorlab $<TARGET_FILE:priorlab> --json)
set_tests_properties(Bench.UpdateReferenceOnPortableKernels PROPERTIES
  LABELS "bench" TIMEOUT 900
  PASS_REGULAR_EXPRESSION "\"kernels\": \"portable\".*\"ratio_to_reference\""
  ENVIRONMENT "PRIORLAB_PLUGIN_PATH=;OPENBLAS_NUM_THREADS=1")

# tools/time_split (where a policy's test time goes: standing against moving, and flow by flow
# against the demonstrator) against hand-computed values and demonstrators_eval's own mean.
if(TARGET demonstrators_eval)
  add_test(NAME Tools.TimeSplitCountsStandingAndPairsTheDemonstratorsFlows
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/time_split_test.py
                   ${PROJECT_SOURCE_DIR}/tools/time_split ${CMAKE_BINARY_DIR})
  set_tests_properties(Tools.TimeSplitCountsStandingAndPairsTheDemonstratorsFlows PROPERTIES TIMEOUT 120
    ENVIRONMENT "PRIORLAB_PLUGIN_PATH=")
endif()

# tools/run_summary (a run's figures as the notes quote them) against values computed by hand.
add_test(NAME Tools.RunSummaryCountsOutcomesWilsonIntervalAndTrainingBins
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_summary_test.py ${PROJECT_SOURCE_DIR}/tools/run_summary)
set_tests_properties(Tools.RunSummaryCountsOutcomesWilsonIntervalAndTrainingBins PROPERTIES TIMEOUT 60)

# tools/leader_gaps (how a driver follows the vehicle ahead, from a scene trace) against counts by
# hand on a trace written by the test.
add_test(NAME Tools.LeaderGapsCountsOverspeedBehindALeaderAndTheSecondBeforeACollision
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/leader_gaps_test.py ${PROJECT_SOURCE_DIR}/tools/leader_gaps)
set_tests_properties(Tools.LeaderGapsCountsOverspeedBehindALeaderAndTheSecondBeforeACollision PROPERTIES TIMEOUT 60)
