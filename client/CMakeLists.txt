# vigil: the command line. Depends on the core and the report, never the
# reverse.
add_executable(vigil
  vigil_main.cc
  cli_common.cc
  maps_command.cc
  signal_command.cc
  sim_command.cc
  sweep_command.cc
  analyze_command.cc
  report_command.cc
  remote.cc
  remote_commands.cc
  submit_command.cc
  sweep_commands.cc
  results_commands.cc
  trial_command.cc
  workers_command.cc
  telemetry_writer.cc
  heatmap_image.cc
)
target_link_libraries(vigil PRIVATE vigil_catalog vigil_report vigil_proto vigil_rpc CLI11::CLI11 nlohmann_json::nlohmann_json)
