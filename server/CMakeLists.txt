# vigild: the server. Depends on core/, db/ and the generated API, never the
# reverse.
add_executable(vigild
  vigild_main.cc
  server_state.cc
  sweep_service.cc
  worker_service.cc
  trial_service.cc
  map_service.cc
  metrics.cc
  rest_api.cc
)
target_link_libraries(vigild PRIVATE vigil_db vigil_catalog vigil_proto vigil_rpc PkgConfig::HTTPLIB gRPC::grpc++_reflection
  spdlog::spdlog CLI11::CLI11 nlohmann_json::nlohmann_json)
