// `vigil workers`: the workers vigild knows (WorkerService.ListWorkers),
// most recently heard first, with their threads, rate, when vigild last
// heard from them and their health (why one is unhealthy, and for how long
// it gets no trials). A '*' after "last heard" marks one not connected now:
// "left" (it said it exits) or "silent" (not heard within three heartbeats).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "client/cli_common.h"
#include "client/remote.h"
#include "core/printable.h"
#include "proto/api_json.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil::cli {
namespace {

struct WorkersOptions {
  Remote remote;
  std::string format = "table";
};

int RunWorkers(WorkersOptions& o) {
  int code = kExitOk;
  auto stub = o.remote.Stub<v1::WorkerService>(code);
  if (!stub) return code;
  v1::ListWorkersRequest req;
  v1::ListWorkersResponse resp;
  code = CallRemote(o.remote, 30, [&](grpc::ClientContext* ctx) { return stub->ListWorkers(ctx, req, &resp); });
  if (code != kExitOk) return code;
  if (o.format == "json") {
    nlohmann::json all = nlohmann::json::array();
    for (const v1::WorkerInfo& w : resp.workers()) all.push_back(WorkerToJson(w));
    std::printf("%s\n", all.dump(2).c_str());
    return kExitOk;
  }
  const std::int64_t now = std::chrono::duration_cast<std::chrono::milliseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
  auto ago = [now](std::int64_t ms) {
    char buf[32];
    const double s = std::max<std::int64_t>(0, now - ms) / 1000.0;
    if (s < 120) {
      std::snprintf(buf, sizeof buf, "%.1f s ago", s);
    } else if (s < 7200) {
      std::snprintf(buf, sizeof buf, "%.0f min ago", s / 60);
    } else {
      std::snprintf(buf, sizeof buf, "%.0f h ago", s / 3600);
    }
    return std::string(buf);
  };
  std::printf("%5s  %-20s %-16s %7s %9s  %-13s %s\n", "id", "name", "host", "threads", "trials/s", "last heard",
              "health");
  for (const v1::WorkerInfo& w : resp.workers()) {
    std::string health = "ok";
    if (w.left()) {
      health = "left";
    } else if (!w.connected()) {
      health = "silent";
    } else if (!w.healthy()) {
      health = "unhealthy: " + std::to_string(w.recent_errors()) + " error(s) in a row";
      if (w.paused_until_unix_ms() > now) {
        char buf[48];
        std::snprintf(buf, sizeof buf, ", no trials for %.1f s", (w.paused_until_unix_ms() - now) / 1000.0);
        health += buf;
      }
      health += "; last: " + w.last_error();
    } else if (w.errors() > 0) {
      health = "ok (" + std::to_string(w.errors()) + " error(s) before its last result)";
    }
    std::printf("%5lld  %-20s %-16s %7d %9.1f  %-13s %s\n", static_cast<long long>(w.id()), TerminalSafe(w.name()).c_str(),
                TerminalSafe(w.host()).c_str(), w.threads(), w.trials_per_second(),
                (w.connected() ? ago(w.last_heard_unix_ms()) : ago(w.last_heard_unix_ms()) + "*").c_str(),
                TerminalSafe(health).c_str());
  }
  if (resp.workers_size() == 0) std::printf("(no workers have registered)\n");
  return kExitOk;
}

}  // namespace

void RegisterWorkersCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<WorkersOptions>();
  CLI::App* c = AddRemoteCommand(
      app, exit_code, "workers",
      "The workers vigild knows, most recently heard first: threads, rate, last heard, health", o, RunWorkers);
  c->add_option("--format", o->format, "table or json")->check(CLI::IsMember({"table", "json"}));
}

}  // namespace vigil::cli
