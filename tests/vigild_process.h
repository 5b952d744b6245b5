// Vigild: a real vigild for the process tests, on ephemeral loopback ports
// (gRPC and REST), its database and log in a scratch folder. Start() waits
// for the two addresses vigild prints on stdout.
#pragma once

#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "tests/process.h"
#include "tests/test_util.h"

namespace vigil::test_util {

// host:port -> port.
inline int PortOf(const std::string& address) { return std::atoi(address.substr(address.rfind(':') + 1).c_str()); }

class Vigild {
 public:
  // The vigild these tests run: the build's, or $VIGIL_TEST_VIGILD (to run
  // a test against another build, e.g. to see it fail before a fix).
  static std::string Binary() {
    const char* other = std::getenv("VIGIL_TEST_VIGILD");
    return other && *other ? other : VIGILD_PATH;
  }
  // `extra` follows the loopback ports, the database in `dir` and --maps.
  Vigild(const ScratchDir& dir, const std::vector<std::string>& extra) : db_(dir.str() + "/vigil.db") {
    std::vector<std::string> argv = {Binary(), "--listen", "127.0.0.1:0", "--http-listen", "127.0.0.1:0",
                                     "--db",      db_,        "--maps",      VIGIL_SHARED_MAPS_DIR};
    argv.insert(argv.end(), extra.begin(), extra.end());
    proc_ = std::make_unique<Process>(argv, dir.str() + "/vigild.log");
  }
  // Waits for the two addresses vigild prints on stdout.
  bool Start() {
    if (!proc_->WaitForLog("\nlistening on ")) return false;
    std::istringstream in(proc_->Log());
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("rest api on ", 0) == 0) rest_ = line.substr(12);
      if (line.rfind("listening on ", 0) == 0) grpc_ = line.substr(13);
    }
    return !rest_.empty() && !grpc_.empty();
  }
  bool running() { return proc_->running(); }
  pid_t pid() const { return proc_->pid(); }
  void Kill(int sig) const { proc_->Kill(sig); }
  // Exit code (or 128 + signal); -1 if still running after `seconds`.
  int Wait(int seconds) { return proc_->Wait(seconds); }
  std::string Log() const { return proc_->Log(); }
  const std::string& db() const { return db_; }
  const std::string& grpc_address() const { return grpc_; }
  int rest_port() const { return PortOf(rest_); }

 private:
  std::string db_;
  std::unique_ptr<Process> proc_;
  std::string rest_, grpc_;
};

}  // namespace vigil::test_util
