// Health asks the database what a write would meet without writing while
// writes succeed: a read of its settings, the faccessat check
// ExperimentStore makes before each write, and the outcome of the store's
// last real writes. A probe that really wrote would change the database at
// every call, and the probe is open to anyone; only while writes fail does
// a check write (a row rewritten as it is), to see them succeed again.
#include "server/health_check.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>

namespace vigil::server {
namespace {

std::int64_t WallMs() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

}  // namespace

HealthCheck::HealthCheck(ExperimentStore& store, std::string db_path) : store_(store), db_path_(std::move(db_path)) {
  store_.OnWritesChange([](const WriteHealth& w) {
    if (w.failing) {
      spdlog::error("database writes failing: {} (health: NOT_SERVING until a write succeeds again)", w.error);
    } else {
      spdlog::info("database writes succeed again after {} failed write calls over {:.1f} s (health: SERVING)",
                   w.failed, static_cast<double>(WallMs() - w.since_ms) / 1000.0);
    }
  });
}

HealthCheck::~HealthCheck() { store_.OnWritesChange({}); }

DatabaseHealth HealthCheck::Check(std::int64_t now_ms) {
  std::lock_guard lock(mu_);
  if (checked_ms_ >= 0 && now_ms - checked_ms_ < 500) return last_;
  const bool first = checked_ms_ < 0;
  checked_ms_ = now_ms;
  DatabaseHealth h;
  if (auto settings = store_.Settings(); !settings.ok()) {
    h.database = "unreadable: " + settings.status().message();
  } else {
    h.serving = true;
    h.database = "ok";
    // The check ExperimentStore makes before each write (faccessat with the
    // effective ids: root may write a folder without write bits, nobody a
    // read-only file system), so that health says what a write would meet.
    const std::filesystem::path db = db_path_;
    const std::string folder = db.parent_path().empty() ? "." : db.parent_path().string();
    for (const std::string& p : {folder, db.string()}) {
      if (faccessat(AT_FDCWD, p.c_str(), W_OK, AT_EACCESS) != 0 && errno != ENOENT) {
        h.serving = false;
        h.database = "read-only: " + p + ": " + std::strerror(errno);
        break;
      }
    }
  }
  const bool access_ok = h.serving;
  if (access_ok != last_access_ok_ && !first) {
    if (access_ok) {
      spdlog::info("health: the database is readable and writable again");
    } else {
      spdlog::warn("health: not serving (database {})", h.database);
    }
  }
  last_access_ok_ = access_ok;
  if (h.serving) {
    store_.ProbeWrites();  // nothing unless writes are failing
    if (const WriteHealth w = store_.Writes(); w.failing) {
      h.serving = false;
      h.database = "writes failing: " + w.error;
    }
  }
  last_ = h;
  return h;
}

}  // namespace vigil::server
