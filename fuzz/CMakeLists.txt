# libFuzzer targets, one per parser that reads outside data (docs/FUZZING.md).
# Only built with -DVIGIL_FUZZ=ON under clang (see the top CMakeLists.txt);
# each links the parts it fuzzes and nothing else, so the fuzz build stays
# a core/ build: no gRPC, no SQLite.
set(VIGIL_FUZZ_TARGETS map_yaml pgm patrol_graph map_scenario sweep_spec trial_csv rest_request)
foreach(t IN LISTS VIGIL_FUZZ_TARGETS)
  add_executable(${t}_fuzz ${t}_fuzz.cc)
  target_link_libraries(${t}_fuzz PRIVATE vigil_core)
  target_link_options(${t}_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()
# The REST request path's pure parts: the trial table's query parsing and
# paging (server/trial_table_view.cc alone; the cache that needs the server
# is in trial_table_cache.cc, not linked here).
target_sources(rest_request_fuzz PRIVATE ${CMAKE_SOURCE_DIR}/server/trial_table_view.cc)
