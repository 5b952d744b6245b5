// vigild: the vigil server. It keeps the experiment queue and results in
// one SQLite file (only vigild opens it) and serves the gRPC API of
// proto/vigil/v1/vigil.proto, the standard health service and reflection.
// SIGTERM or SIGINT stops it cleanly: in-flight calls get a few seconds to
// finish; anything not committed by then is simply redone by the workers.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <thread>

#include "server/services.h"

int main(int argc, char** argv) {
  using namespace vigil;
  server::ServerOptions o;
  std::string log_level = "info";
  CLI::App app{"vigild — the vigil experiment server"};
  app.add_option("--db", o.db_path, "SQLite database file")->capture_default_str();
  app.add_option("--listen", o.listen, "gRPC address to listen on")->capture_default_str();
  app.add_option("--maps", o.map_dirs, "Folder of maps (repeatable; then VIGIL_MAP_PATH and the built-in maps/)")
      ->check(CLI::ExistingDirectory)
      ->take_all();
  app.add_option("--lease-ms", o.lease_ms, "How long a worker holds claimed trials without a heartbeat")
      ->check(CLI::Range(100, 3600000))
      ->capture_default_str();
  app.add_option("--heartbeat-ms", o.heartbeat_ms, "How often workers heartbeat")
      ->check(CLI::Range(50, 600000))
      ->capture_default_str();
  app.add_option("--max-attempts", o.max_attempts, "Failures before a trial is failed for good")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--max-trials", o.max_trials_per_sweep, "Most trials one sweep may have")->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  spdlog::set_level(spdlog::level::from_str(log_level));
  if (o.heartbeat_ms >= o.lease_ms) {
    spdlog::error("--heartbeat-ms ({}) must be shorter than --lease-ms ({})", o.heartbeat_ms, o.lease_ms);
    return 2;
  }

  // Signals are taken by one thread with sigwait, never in a handler.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  auto store = ExperimentStore::Open(o.db_path);
  if (!store.ok()) {
    spdlog::error("{}", store.status().message());
    return 1;
  }
  server::ServerState state(o, std::move(store).value());
  server::SweepServiceImpl sweeps(state);
  server::WorkerServiceImpl workers(state);
  server::TrialServiceImpl trials(state);
  server::MapServiceImpl maps(state);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(o.listen, grpc::InsecureServerCredentials(), &port);
  builder.SetMaxReceiveMessageSize(16 << 20);  // a sweep spec or a result batch; larger is refused
  builder.RegisterService(&sweeps);
  builder.RegisterService(&workers);
  builder.RegisterService(&trials);
  builder.RegisterService(&maps);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    spdlog::error("cannot listen on {}", o.listen);
    return 1;
  }
  // The real address (an ephemeral ":0" becomes a port): tests read it.
  const std::string host = o.listen.substr(0, o.listen.rfind(':'));
  spdlog::info("vigild listening on {}:{} (database {}, lease {} ms)", host, port, o.db_path, o.lease_ms);
  std::printf("listening on %s:%d\n", host.c_str(), port);
  std::fflush(stdout);

  std::thread waiter([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    spdlog::info("signal {}: shutting down", sig);
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(5));
  });
  server->Wait();
  waiter.join();
  spdlog::info("vigild stopped");
  return 0;
}
