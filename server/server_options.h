// ServerOptions: everything vigild is told at start (its flags, in
// server/vigild_main.cc), read-only once ServerState holds it. Defaults are
// the documented ones (README, docs/API.md); the bounds on memory and
// threads are explained in docs/RUNTIME.md, "Memory bounds".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "db/experiment_store.h"

namespace vigil::server {

struct ServerOptions {
  std::string db_path = "./var/vigil.db";
  std::string listen = "127.0.0.1:50051";
  std::vector<std::string> map_dirs;
  std::int64_t lease_ms = 30000;      // a claim is held this long without a heartbeat
  std::int64_t heartbeat_ms = 5000;   // workers heartbeat this often
  int max_attempts = 3;               // a trial that fails this often is failed
  WorkerErrorPolicy worker_errors;    // when a worker that keeps failing gets no trials
  WorkerRoster workers;               // --forget-workers-ms, --max-workers
  std::uint64_t max_trials_per_sweep = 10'000'000;
  int max_trial_steps = 1'000'000;    // a new sweep's longest trial (the paper's run 2,000)
  int default_bootstrap = 10000;
  std::string token;                      // "" : no authentication
  std::string tls_cert, tls_key;          // PEM files; both or neither
  std::string http_listen = "127.0.0.1:8080";  // REST/JSON API; "" : off
  std::int64_t max_request_bytes = 4 << 20;    // a gRPC message or REST body
  int http_threads = 256;                      // REST connections served at once
  std::int64_t http_header_timeout_ms = 10000; // a REST request's headers must be in by then
  std::string web_root;                        // the page's files; "" : no page
  // Memory and threads (docs/RUNTIME.md, "Memory bounds").
  int max_streams = 128;                       // live streams open at once, per front door
  std::int64_t watch_buffer_bytes = 8 << 20;   // telemetry frames one watcher may fall behind
  std::int64_t report_cache_bytes = 32 << 20;  // computed analyses kept
  std::int64_t table_cache_bytes = 64 << 20;   // built trial tables kept (TrialTableCache)
  int replay_worlds = 8;                       // replay worlds kept (WorldCache), ~10-20 MB each
  int analysis_threads = 2;                    // analyses run at once, one thread each
  int max_bootstrap = 20000;                   // resamples one results request may ask for
};

}  // namespace vigil::server
