# vigil_core: the simulation, free of I/O and networking. Parsers take bytes
# already in memory; nothing here opens a file or a socket.
add_library(vigil_core
  occupancy_grid.cc
  pgm_image.cc
  map_yaml.cc
  patrol_graph.cc
  free_space.cc
  path_planner.cc
  signal_map.cc
  map_bundle.cc
)
target_include_directories(vigil_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vigil_core PRIVATE yaml-cpp PUBLIC Threads::Threads)

# vigil_catalog: finds maps on the search path and reads their files.
add_library(vigil_catalog map_catalog.cc)
target_link_libraries(vigil_catalog PUBLIC vigil_core PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(vigil_catalog PRIVATE
  VIGIL_BUILTIN_MAPS_DIR="${VIGIL_BUILTIN_MAPS_DIR}")

if(VIGIL_BUILD_TESTS)
  # Unit tests live beside the code they test (x.cc, x_test.cc).
  add_executable(core_tests
    pgm_image_test.cc
    map_yaml_test.cc
    patrol_graph_test.cc
    free_space_test.cc
    path_planner_test.cc
    signal_map_test.cc
    map_bundle_test.cc
  )
  target_link_libraries(core_tests PRIVATE vigil_core GTest::gtest_main)
  gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)
endif()
