# Integration tests: real files on disk, the real `vigil` binary.
add_executable(integration_tests
  map_catalog_test.cc
  shipped_maps_test.cc
  signal_cli_test.cc
)
target_link_libraries(integration_tests PRIVATE vigil_catalog GTest::gtest_main)
target_compile_definitions(integration_tests PRIVATE
  VIGIL_SHARED_MAPS_DIR="${VIGIL_SHARED_MAPS_DIR}"
  VIGIL_PROJECT_MAPS_DIR="${CMAKE_SOURCE_DIR}/maps"
  VIGIL_CLI_PATH="$<TARGET_FILE:vigil>")
add_dependencies(integration_tests vigil)
gtest_discover_tests(integration_tests DISCOVERY_TIMEOUT 60)
