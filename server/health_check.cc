// Health asks the database what a write would meet without writing: a read
// of its settings, then the faccessat check ExperimentStore makes before
// each write. A probe that really wrote would change the database at every
// call, and the probe is open to anyone.
#include "server/health_check.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace vigil::server {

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
  if (h.serving != last_.serving && !first) {
    if (h.serving) {
      spdlog::info("health: serving again (database {})", h.database);
    } else {
      spdlog::warn("health: not serving (database {})", h.database);
    }
  }
  last_ = h;
  return h;
}

}  // namespace vigil::server
