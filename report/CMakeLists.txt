# vigil_report: what people read of the analysis — the analysis report's
# table, JSON and CSV, the reproduction report's HTML page with its SVG
# charts, the map pictures as PNG, and the paper's numbers with the rules
# that compare them. It links vigil_core and nothing else of vigil; core
# links nothing of it, so vigil-worker, which runs trials, carries none of
# it. Like core, it does no I/O: every writer returns bytes.

# The paper's numbers (report/paper-numbers.json) are compiled in, so that
# `vigil report` works from any folder; editing the file re-runs CMake.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/paper-numbers.json VIGIL_PAPER_NUMBERS_JSON)
configure_file(paper_numbers_builtin.cc.in ${CMAKE_CURRENT_BINARY_DIR}/paper_numbers_builtin.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/paper-numbers.json)
add_library(vigil_report STATIC
  analysis_report.cc
  paper_claims.cc
  ${CMAKE_CURRENT_BINARY_DIR}/paper_numbers_builtin.cc
  svg_chart.cc
  reproduction_report.cc
  patrol_study.cc
  adaptive_study.cc
  raster.cc
)
target_link_libraries(vigil_report PUBLIC vigil_core PRIVATE PNG::PNG nlohmann_json::nlohmann_json)

if(VIGIL_BUILD_TESTS)
  # Unit tests live beside the code they test (x.cc, x_test.cc).
  add_executable(report_tests
    analysis_report_test.cc
    paper_claims_test.cc
    svg_chart_test.cc
    raster_test.cc
    patrol_study_test.cc
    adaptive_study_test.cc
  )
  target_link_libraries(report_tests PRIVATE vigil_report PNG::PNG nlohmann_json::nlohmann_json GTest::gtest_main)
  gtest_discover_tests(report_tests DISCOVERY_TIMEOUT 60)
endif()
