# vigil_catalog: finds maps on the search path and reads their files. It is
# the file-reading side of the maps, kept out of core/ so that vigil_core
# does no I/O; it links the core (to build the bundles), never the reverse.
add_library(vigil_catalog map_catalog.cc)
target_link_libraries(vigil_catalog PUBLIC vigil_core PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(vigil_catalog PRIVATE
  VIGIL_BUILTIN_MAPS_DIR="${VIGIL_BUILTIN_MAPS_DIR}")

if(VIGIL_BUILD_TESTS)
  # Against real files, written to scratch folders (tests/test_util.h).
  add_executable(catalog_tests map_catalog_test.cc)
  target_link_libraries(catalog_tests PRIVATE vigil_catalog GTest::gtest_main)
  gtest_discover_tests(catalog_tests DISCOVERY_TIMEOUT 60)
endif()
