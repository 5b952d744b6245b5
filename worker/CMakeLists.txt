# vigil-worker: claims trials from vigild over gRPC and runs them on the core.
find_package(spdlog REQUIRED)

# Everything but main(), so the tests run the same code.
add_library(vigil_worker STATIC worker.cc lease_book.cc sweep_plans.cc result_outbox.cc claim_sizer.cc rpc_retry.cc
                                map_supply.cc telemetry_stream.cc)
target_link_libraries(vigil_worker
  PUBLIC vigil_catalog vigil_proto vigil_rpc Threads::Threads
  PRIVATE spdlog::spdlog nlohmann_json::nlohmann_json)

add_executable(vigil-worker worker_main.cc)
target_link_libraries(vigil-worker PRIVATE vigil_worker CLI11::CLI11 spdlog::spdlog)
set_target_properties(vigil-worker PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/worker")

if(VIGIL_BUILD_TESTS)
  add_executable(worker_tests worker_test.cc map_supply_test.cc lease_book_test.cc result_outbox_test.cc
                              claim_sizer_test.cc rpc_retry_test.cc sweep_plans_test.cc)
  target_link_libraries(worker_tests PRIVATE vigil_worker spdlog::spdlog nlohmann_json::nlohmann_json
                                             GTest::gtest_main)
  target_compile_definitions(worker_tests PRIVATE
    VIGIL_SHARED_MAPS_DIR="${CMAKE_SOURCE_DIR}/../shared/maps/patrolling_sim")
  gtest_discover_tests(worker_tests DISCOVERY_TIMEOUT 60)
endif()
