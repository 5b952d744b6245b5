# vigil_core: the simulation, free of I/O and networking. Parsers take bytes
# already in memory; nothing here opens a file or a socket (the map files
# are read by catalog/, library vigil_catalog, which links this one).
# The simulation, the sweep and the statistics; what people read of them
# (tables, pages, charts, pictures) is report/, library vigil_report.
add_library(vigil_core
  occupancy_grid.cc
  pgm_image.cc
  map_yaml.cc
  patrol_graph.cc
  free_space.cc
  jump_table.cc
  path_planner.cc
  signal_map.cc
  map_bundle.cc
  map_file_set.cc
  trial_params.cc
  goal_rule.cc
  sweep_spec.cc
  params_json.cc
  trial_table.cc
  world_cache.cc
  stats.cc
  analysis.cc
  trial_world.cc
  trial.cc
  graph_paths.cc
  patrol_registry.cc
  patrol_support.cc
  patrol_sebs.cc
  patrol_gbs.cc
  patrol_cbls.cc
  patrol_tour.cc
  graph_partition.cc
  patrol_cyc.cc
  patrol_msp.cc
  patrol_dta.cc
  patrol_dtag.cc
  patrol_dtap.cc
  patrol_rand.cc
  patrol_cr.cc
  patrol_hcr.cc
  patrol_hpcc.cc
  role_registry.cc
  role_static.cc
  role_give_up.cc
  role_recruit.cc
  role_threshold.cc
  role_threshold_learn.cc
  search_registry.cc
  search_pso.cc
  search_ecoli.cc
  search_hcpso.cc
)
target_include_directories(vigil_core PUBLIC ${CMAKE_SOURCE_DIR})
find_package(Boost 1.74 REQUIRED CONFIG COMPONENTS headers)  # Boost.Math's distributions
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)            # SHA-256 of map files (libcrypto only)
target_link_libraries(vigil_core PRIVATE yaml-cpp Boost::headers OpenSSL::Crypto
                      PUBLIC nlohmann_json::nlohmann_json Threads::Threads)

# The built-in sweep specs, presets/NAME.json for preset NAME, are compiled
# in too (sweep_presets.cc.in), each file's text as it is but for its final
# newline; adding, removing or editing one re-runs CMake.
file(GLOB VIGIL_PRESET_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/presets/*.json)
set(VIGIL_PRESET_ENTRIES "")
foreach(preset_file ${VIGIL_PRESET_FILES})
  get_filename_component(preset_name ${preset_file} NAME_WLE)
  if(NOT preset_name MATCHES "^[A-Za-z0-9_-]+$")
    message(FATAL_ERROR "${preset_file}: a preset's name is letters, digits, '_' and '-'")
  endif()
  file(READ ${preset_file} preset_text)
  string(REGEX REPLACE "\n$" "" preset_text "${preset_text}")
  string(FIND "${preset_text}" ")vigil_preset\"" preset_clash)
  if(NOT preset_clash EQUAL -1)
    message(FATAL_ERROR "${preset_file}: holds the text that ends its string in the generated source")
  endif()
  string(APPEND VIGIL_PRESET_ENTRIES "      {\"${preset_name}\", R\"vigil_preset(${preset_text})vigil_preset\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${preset_file})
endforeach()
configure_file(sweep_presets.cc.in ${CMAKE_CURRENT_BINARY_DIR}/sweep_presets.cc @ONLY)
target_sources(vigil_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/sweep_presets.cc)

if(VIGIL_BUILD_TESTS)
  # Unit tests live beside the code they test (x.cc, x_test.cc).
  add_executable(core_tests
    occupancy_grid_test.cc
    pgm_image_test.cc
    map_yaml_test.cc
    patrol_graph_test.cc
    free_space_test.cc
    jump_table_test.cc
    path_planner_test.cc
    signal_map_test.cc
    map_bundle_test.cc
    map_file_set_test.cc
    random_test.cc
    trial_params_test.cc
    params_json_test.cc
    patrol_sebs_test.cc
    patrol_support_test.cc
    patrol_gbs_test.cc
    patrol_cbls_test.cc
    patrol_tour_test.cc
    graph_partition_test.cc
    patrol_cyc_test.cc
    patrol_msp_test.cc
    patrol_dtag_test.cc
    patrol_dtap_test.cc
    patrol_rand_test.cc
    patrol_cr_test.cc
    patrol_hcr_test.cc
    patrol_hpcc_test.cc
    graph_paths_test.cc
    search_algorithms_test.cc
    role_policy_test.cc
    goal_rule_test.cc
    trial_test.cc
    stats_test.cc
    sweep_spec_test.cc
    trial_table_test.cc
    analysis_test.cc
  )
  target_link_libraries(core_tests PRIVATE vigil_core nlohmann_json::nlohmann_json GTest::gtest_main)
  gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)
endif()
