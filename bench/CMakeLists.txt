# Speed budgets are measured here, never in timed tests (docs/PERFORMANCE.md).
add_executable(core_bench core_bench.cc)
target_link_libraries(core_bench PRIVATE vigil_catalog benchmark::benchmark)
target_compile_definitions(core_bench PRIVATE
  VIGIL_SHARED_MAPS_DIR="${CMAKE_SOURCE_DIR}/../shared/maps/patrolling_sim"
  VIGIL_PROJECT_MAPS_DIR="${CMAKE_SOURCE_DIR}/maps")

add_executable(trial_bench trial_bench.cc)
target_link_libraries(trial_bench PRIVATE vigil_catalog benchmark::benchmark)
target_compile_definitions(trial_bench PRIVATE
  VIGIL_SHARED_MAPS_DIR="${CMAKE_SOURCE_DIR}/../shared/maps/patrolling_sim"
  VIGIL_PROJECT_MAPS_DIR="${CMAKE_SOURCE_DIR}/maps")

add_executable(analysis_bench analysis_bench.cc)
target_link_libraries(analysis_bench PRIVATE vigil_core benchmark::benchmark)

# The store alone: claims and reports of the paper preset, no gRPC.
add_executable(store_bench store_bench.cc)
target_link_libraries(store_bench PRIVATE vigil_db CLI11::CLI11)

# Queue throughput through vigild: run bench/queue_bench.sh.
add_executable(queue_bench queue_bench.cc)
target_link_libraries(queue_bench PRIVATE vigil_worker CLI11::CLI11)

# Many clients polling status and results over gRPC and REST while workers
# run a sweep: run bench/load_bench.sh.
add_executable(load_bench load_bench.cc)
target_link_libraries(load_bench PRIVATE vigil_rpc vigil_proto PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
  Threads::Threads CLI11::CLI11)

# Fixed trial work (seeds 1..COUNT) for callgrind's instruction counts.
add_executable(trial_count trial_count.cc)
target_link_libraries(trial_count PRIVATE vigil_catalog)
target_compile_definitions(trial_count PRIVATE
  VIGIL_SHARED_MAPS_DIR="${CMAKE_SOURCE_DIR}/../shared/maps/patrolling_sim"
  VIGIL_PROJECT_MAPS_DIR="${CMAKE_SOURCE_DIR}/maps")
