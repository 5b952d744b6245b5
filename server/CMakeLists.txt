# vigild: the server. Depends on core/, report/, catalog/, db/ and the generated API, never the
# reverse. Everything but main() is the library vigil_server, so that its
# unit tests link the same code.

# Under the sanitizers, two of gcc 12's warnings about the REST server's
# headers are not about vigil's code: TSan does not model Asio's handler
# fences (std_fenced_block is an atomic_thread_fence: -Wtsan), so they give
# way to the scheduler's mutex, which orders a handler's hand-off to its
# thread as TSan can see; and under ASan gcc 12 warns falsely of
# maybe-uninitialized inside <regex> (the route patterns).
if(VIGIL_SANITIZE STREQUAL "thread")
  add_compile_definitions(BOOST_ASIO_DISABLE_FENCED_BLOCK)
elseif(VIGIL_SANITIZE STREQUAL "address")
  add_compile_options(-Wno-maybe-uninitialized)
endif()

add_library(vigil_server STATIC
  server_state.cc
  claim_waits.cc
  api_convert.cc
  auth.cc
  call_slots.cc
  health_check.cc
  map_cache.cc
  sweep_plans.cc
  sweep_rates.cc
  sweep_reports.cc
  telemetry_hub.cc
  bounded_pool.cc
  report_cache.cc
  sweep_service.cc
  worker_service.cc
  trial_service.cc
  trial_replay.cc
  trial_table_view.cc
  trial_table_cache.cc
  memory_release.cc
  worker_activity.cc
  map_service.cc
  metrics.cc
  rest_util.cc
  rest_api.cc
  rest_server.cc
  http_message.cc
  static_files.cc
  rest_sweeps.cc
  rest_trials.cc
  rest_maps.cc
  rest_workers.cc
)
find_package(OpenSSL REQUIRED)  # rest_server.cc's TLS connections (Asio's ssl::stream)
find_package(ZLIB REQUIRED)     # rest_server.cc: gzip answers, gzip bodies
find_package(Boost 1.74 REQUIRED CONFIG COMPONENTS headers)  # headers only: Beast (HTTP parser) and Asio under the REST port
target_link_libraries(vigil_server PUBLIC vigil_db vigil_catalog vigil_report vigil_proto vigil_rpc
  OpenSSL::SSL spdlog::spdlog nlohmann_json::nlohmann_json PRIVATE Boost::headers ZLIB::ZLIB)

add_executable(vigild vigild_main.cc)
target_link_libraries(vigild PRIVATE vigil_server gRPC::grpc++_reflection CLI11::CLI11)
# A build serves the source tree's web/ (an install, share/vigil/web).
target_compile_definitions(vigild PRIVATE VIGIL_SOURCE_WEB_DIR="${CMAKE_SOURCE_DIR}/web")

if(VIGIL_BUILD_TESTS)
  add_executable(server_tests rest_util_test.cc trial_table_view_test.cc worker_activity_test.cc map_cache_test.cc
                              worker_service_test.cc report_cache_test.cc bounded_pool_test.cc
                              auth_test.cc static_files_test.cc http_message_test.cc rest_server_test.cc)
  target_link_libraries(server_tests PRIVATE vigil_server vigil_worker GTest::gtest_main)  # vigil_worker: PlanSweep, as a worker decodes a claim
  target_compile_definitions(server_tests PRIVATE VIGIL_SHARED_MAPS_DIR="${VIGIL_SHARED_MAPS_DIR}")
  gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60)
endif()
