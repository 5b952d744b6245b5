# Integration tests: real files on disk, the real `vigil` binary.
add_executable(integration_tests
  map_catalog_test.cc
  shipped_maps_test.cc
  signal_cli_test.cc
  sim_cli_test.cc
  sweep_cli_test.cc
)
target_link_libraries(integration_tests PRIVATE vigil_catalog nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(integration_tests PRIVATE
  VIGIL_SHARED_MAPS_DIR="${VIGIL_SHARED_MAPS_DIR}"
  VIGIL_PROJECT_MAPS_DIR="${CMAKE_SOURCE_DIR}/maps"
  VIGIL_CLI_PATH="$<TARGET_FILE:vigil>")
add_dependencies(integration_tests vigil)
gtest_discover_tests(integration_tests DISCOVERY_TIMEOUT 60)

# The sweep-spec schema in docs/ and the validator must agree.
add_test(NAME sweep_spec_schema_matches_validator
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sweep_schema_check.py
                 $<TARGET_FILE:vigil> ${CMAKE_SOURCE_DIR}/docs/sweep-spec.schema.json ${VIGIL_SHARED_MAPS_DIR})

# The service: real vigild and vigil-worker processes on loopback.
if(TARGET vigild AND TARGET vigil-worker)
  add_executable(service_tests service_test.cc)
  target_link_libraries(service_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
  target_include_directories(service_tests PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(service_tests PRIVATE
    VIGIL_SHARED_MAPS_DIR="${VIGIL_SHARED_MAPS_DIR}"
    VIGIL_CLI_PATH="$<TARGET_FILE:vigil>"
    VIGILD_PATH="$<TARGET_FILE:vigild>"
    VIGIL_WORKER_PATH="$<TARGET_FILE:vigil-worker>")
  add_dependencies(service_tests vigil vigild vigil-worker)
  gtest_discover_tests(service_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  add_subdirectory(python)
endif()

# Malformed requests through both front doors (gRPC and REST) of a real
# vigild: each is refused with the right code and a message naming the
# field, the server keeps serving, and the database is left as it was.
if(TARGET vigild)
  add_executable(bad_input_tests bad_input_test.cc)
  target_link_libraries(bad_input_tests PRIVATE vigil_proto PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
    SQLite::SQLite3 GTest::gtest_main)
  target_include_directories(bad_input_tests PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(bad_input_tests PRIVATE
    VIGIL_SHARED_MAPS_DIR="${VIGIL_SHARED_MAPS_DIR}"
    VIGILD_PATH="$<TARGET_FILE:vigild>")
  add_dependencies(bad_input_tests vigild)
  gtest_discover_tests(bad_input_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()

# Faults, for real (issue 6): workers killed and frozen, vigild killed and
# restarted, a read-only database folder, a full disk (a small tmpfs: needs
# root, skipped otherwise). About 5-15 s per scenario.
if(TARGET vigild AND TARGET vigil-worker)
  add_executable(fault_tests fault_test.cc)
  target_link_libraries(fault_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
  target_include_directories(fault_tests PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(fault_tests PRIVATE
    VIGIL_SHARED_MAPS_DIR="${VIGIL_SHARED_MAPS_DIR}"
    VIGIL_CLI_PATH="$<TARGET_FILE:vigil>"
    VIGILD_PATH="$<TARGET_FILE:vigild>"
    VIGIL_WORKER_PATH="$<TARGET_FILE:vigil-worker>")
  add_dependencies(fault_tests vigil vigild vigil-worker)
  gtest_discover_tests(fault_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
