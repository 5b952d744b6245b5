// HealthCheck: what /healthz and the gRPC health service report. Serving
// means the database answers a query and can be written (new sweeps,
// claims and results can be stored); a read-only database still serves
// reads, but is not serving in this sense, because the queue cannot move.
//
// It is open to callers without the token, so the check itself runs at
// most every 500 ms, whoever asks; between checks the last answer is
// given. A change between serving and not is logged. Thread-safe.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>

#include "db/experiment_store.h"

namespace vigil::server {

struct DatabaseHealth {
  bool serving = false;
  std::string database;  // "ok", or what is wrong ("read-only: ...", "unreadable: ...")
};

class HealthCheck {
 public:
  // `store` must outlive the check; `db_path` is its file (--db).
  HealthCheck(ExperimentStore& store, std::string db_path) : store_(store), db_path_(std::move(db_path)) {}

  // The health at `now_ms` (Unix ms), checked again if the last check is
  // 500 ms old or more.
  DatabaseHealth Check(std::int64_t now_ms);

 private:
  ExperimentStore& store_;
  const std::string db_path_;
  std::mutex mu_;
  DatabaseHealth last_;
  std::int64_t checked_ms_ = -1;
};

}  // namespace vigil::server
