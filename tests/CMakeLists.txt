# gcc 12 at -O1 with a sanitizer warns "may be used uninitialized" inside
# libstdc++'s <regex> (std::function moved in _NFA::_M_insert_subexpr_end),
# which four of these tests include: a false positive of that combination
# only; build/ keeps the warning as an error.
# VIGIL_SANITIZED: for the budgets a sanitizer's allocator breaks (RSS,
# tests/raw_socket.h).
if(VIGIL_SANITIZE)
  add_compile_options(-Wno-maybe-uninitialized)
  add_compile_definitions(VIGIL_SANITIZED=1)
endif()

# A TSan build (tests/sanitizers/run.sh thread) leaves out the suites of
# one thread: the CLI's local commands and the trial goldens, pure
# computation that ASan covers and TSan would run 5-15 times slower.
if(NOT VIGIL_SANITIZE STREQUAL "thread")
# Integration tests: real files on disk, the real `vigil` binary.
add_executable(integration_tests
  shipped_maps_test.cc
  signal_cli_test.cc
  sim_cli_test.cc
  sweep_cli_test.cc
  report_cli_test.cc
)
target_link_libraries(integration_tests PRIVATE vigil_catalog nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(integration_tests PRIVATE
  VIGIL_SHARED_MAPS_DIR="${VIGIL_SHARED_MAPS_DIR}"
  VIGIL_PROJECT_MAPS_DIR="${CMAKE_SOURCE_DIR}/maps"
  VIGIL_CLI_PATH="$<TARGET_FILE:vigil>"
  VIGIL_PAPER_NUMBERS="${CMAKE_SOURCE_DIR}/report/paper-numbers.json")
add_dependencies(integration_tests vigil)
gtest_discover_tests(integration_tests DISCOVERY_TIMEOUT 60)

# Outcome and telemetry goldens: a stratified sample of the paper
# preset and a few telemetry streams against tests/data/, byte for byte.
add_executable(trial_golden_tests trial_golden_test.cc)
target_link_libraries(trial_golden_tests PRIVATE vigil_catalog GTest::gtest_main)
target_compile_definitions(trial_golden_tests PRIVATE
  VIGIL_SHARED_MAPS_DIR="${VIGIL_SHARED_MAPS_DIR}"
  VIGIL_PROJECT_MAPS_DIR="${CMAKE_SOURCE_DIR}/maps"
  VIGIL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(trial_golden_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The sweep-spec schema in docs/ and the validator must agree.
add_test(NAME sweep_spec_schema_matches_validator
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep_schema_check.py
                 $<TARGET_FILE:vigil> ${CMAKE_SOURCE_DIR}/docs/sweep-spec.schema.json ${VIGIL_SHARED_MAPS_DIR})

# The sensitivity study's script on a tiny sweep.
add_test(NAME sensitivity_script
         COMMAND /bin/bash ${CMAKE_CURRENT_SOURCE_DIR}/sensitivity_test.sh
                 $<TARGET_FILE:vigil> ${VIGIL_SHARED_MAPS_DIR} ${CMAKE_SOURCE_DIR}/maps)
set_tests_properties(sensitivity_script PROPERTIES TIMEOUT 300)
endif()

# Tests that run the real vigild, vigil-worker and vigil on loopback.
function(vigil_process_test name source timeout)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} nlohmann_json::nlohmann_json GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    VIGIL_SHARED_MAPS_DIR="${VIGIL_SHARED_MAPS_DIR}"
    VIGIL_PROJECT_MAPS_DIR="${CMAKE_SOURCE_DIR}/maps"
    VIGIL_CLI_PATH="$<TARGET_FILE:vigil>"
    VIGILD_PATH="$<TARGET_FILE:vigild>"
    VIGIL_WORKER_PATH="$<TARGET_FILE:vigil-worker>")
  add_dependencies(${name} vigil vigild vigil-worker)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${timeout})
endfunction()

if(TARGET vigild AND TARGET vigil-worker)
  # The service end to end: exactly once, kills and restarts, token, TLS.
  vigil_process_test(service_tests service_test.cc 300)
  add_subdirectory(python)
  # Faults, for real: workers killed and frozen, vigild killed and
  # restarted, a read-only database folder, a full disk (a small tmpfs:
  # needs root, skipped otherwise). About 5-15 s per scenario.
  vigil_process_test(fault_tests fault_test.cc 300 vigil_core vigil_proto SQLite::SQLite3)
  # A worker that reaches vigild by a DNS name follows it to a new address
  # (a restarted container's) and claims again (a DNS server in the test).
  vigil_process_test(reconnect_tests reconnect_test.cc 120)
  # Maps from vigild: a worker with no maps, a local copy whose
  # hash differs, and a worker that cannot get the map beside healthy ones.
  vigil_process_test(map_fetch_tests map_fetch_test.cc 600 vigil_catalog)
  # Malformed requests through both front doors (gRPC and REST): each is
  # refused with the right code and a message naming the field, the server
  # keeps serving, and the database is left as it was.
  vigil_process_test(bad_input_tests bad_input_test.cc 120 vigil_proto PkgConfig::HTTPLIB SQLite::SQLite3)
  # The REST routes behind the web page, with a real worker, and replays
  # checked against `vigil sim --telemetry`.
  # Hardening: bodies held to the limit before the token, slow
  # clients, SIGTERM, one vigild per port and database. A few s per test.
  vigil_process_test(hardening_tests hardening_test.cc 180 vigil_proto PkgConfig::HTTPLIB SQLite::SQLite3)
  # Streams and memory: watches that end when their
  # client goes, streams that never hold every REST thread, telemetry and
  # report caches bounded in bytes, analyses off the request threads.
  vigil_process_test(watch_memory_tests watch_memory_test.cc 300 vigil_proto vigil_core PkgConfig::HTTPLIB)
  # Big sweeps: grids too large to enumerate,
  # specs of a megabyte, claims while a million trials are stored.
  vigil_process_test(big_sweep_tests big_sweep_test.cc 240 vigil_proto vigil_core PkgConfig::HTTPLIB SQLite::SQLite3)
  # Replays whose client goes away (a reset REST stream, a cancelled gRPC
  # call) stop at once and free their slot; a worker runs the long trial.
  vigil_process_test(replay_stop_tests replay_stop_test.cc 300 vigil_proto)
  vigil_process_test(web_api_tests web_api_test.cc 300 PkgConfig::HTTPLIB)
  # Memory under sustained use: rounds of sweeps, results, pages,
  # replays and watches; vigild's RSS levels off (bench/soak_bench.sh).
  vigil_process_test(soak_tests soak_test.cc 180 PkgConfig::HTTPLIB)
  target_compile_definitions(web_api_tests PRIVATE VIGIL_WEB_ROOT="${CMAKE_SOURCE_DIR}/web")
  # The page's static files against a hostile client: byte ranges, control
  # characters, symlinks and '..' out of the web root.
  vigil_process_test(web_root_tests web_root_test.cc 180)
  target_compile_definitions(web_root_tests PRIVATE VIGIL_WEB_ROOT="${CMAKE_SOURCE_DIR}/web")
  # Not in a sanitized build: the browser, container and Slurm tests drive
  # the same vigild and vigil-worker paths as the suites above, through
  # Chromium, an image built from the sources and Slurm, which would cost
  # minutes and add nothing a sanitizer sees (docs/DEVELOPERS.md).
  if(NOT VIGIL_SANITIZE)
    add_subdirectory(web)
    # deploy/Dockerfile and docker-compose.yml for real, with podman.
    add_subdirectory(container)
    # deploy/slurm's batch script for real, on a Slurm the test starts.
    add_subdirectory(slurm)
  endif()
endif()
