// HealthCheck: what /healthz and the gRPC health service report. Serving
// means the database answers a query and its writes succeed (new sweeps,
// claims and results can be stored): a read-only database, a full disk or
// a device that fails writes still serves reads, but is not serving in
// this sense, because the queue cannot move.
//
// Writes are judged by what the store's real writes met (WriteHealth):
// from the first write call that failed for the disk or the file until a
// write succeeds again with room on the disk. While writes fail, each
// check tries one write that changes nothing (ExperimentStore::ProbeWrites),
// so that health comes back when the disk mends even if no client writes.
// The first failed write and the recovery are logged once each, when they
// happen (whether anyone asks for health or not).
//
// It is open to callers without the token, so the check itself runs at
// most every 500 ms, whoever asks; between checks the last answer is
// given. A change of what the check itself finds (an unreadable database,
// a read-only file or folder) is logged too. Thread-safe.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>

#include "db/experiment_store.h"

namespace vigil::server {

struct DatabaseHealth {
  bool serving = false;
  // "ok", or what is wrong: "unreadable: ...", "read-only: ...",
  // "writes failing: ..." (the first failed write's error).
  std::string database;
};

class HealthCheck {
 public:
  // `store` must outlive the check; `db_path` is its file (--db).
  HealthCheck(ExperimentStore& store, std::string db_path);
  ~HealthCheck();
  HealthCheck(const HealthCheck&) = delete;
  HealthCheck& operator=(const HealthCheck&) = delete;

  // The health at `now_ms` (Unix ms), checked again if the last check is
  // 500 ms old or more.
  DatabaseHealth Check(std::int64_t now_ms);

 private:
  ExperimentStore& store_;
  const std::string db_path_;
  std::mutex mu_;
  DatabaseHealth last_;
  bool last_access_ok_ = true;  // what the check itself found last
  std::int64_t checked_ms_ = -1;
};

}  // namespace vigil::server
