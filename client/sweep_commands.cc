// `vigil list`, `vigil status` and `vigil cancel`: the sweeps vigild holds,
// one sweep's counts, and a sweep stopped. Each is one call of
// SweepService (list pages through ListSweeps until the last page).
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

struct ListOptions {
  Remote remote;
  std::string format = "table";
};

int RunList(ListOptions& o) {
  int code = kExitOk;
  auto stub = o.remote.Stub<v1::SweepService>(code);
  if (!stub) return code;
  nlohmann::json all = nlohmann::json::array();
  v1::ListSweepsRequest req;
  req.set_page_size(1000);
  if (o.format == "table") std::printf("%6s  %-20s %-10s %9s %9s %7s\n", "id", "name", "state", "done", "total", "failed");
  for (;;) {
    v1::ListSweepsResponse resp;
    code = CallRemote(o.remote, 30, [&](grpc::ClientContext* ctx) { return stub->ListSweeps(ctx, req, &resp); });
    if (code != kExitOk) return code;
    for (const v1::Sweep& s : resp.sweeps()) {
      if (o.format == "json") {
        all.push_back(SweepToJson(s));
      } else {
        std::printf("%6lld  %-20s %-10s %9lld %9lld %7lld\n", static_cast<long long>(s.id()), TerminalSafe(s.name()).c_str(),
                    SweepStateName(s.state()), static_cast<long long>(s.done()), static_cast<long long>(s.total()),
                    static_cast<long long>(s.failed()));
      }
    }
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  if (o.format == "json") std::printf("%s\n", all.dump(2).c_str());
  return kExitOk;
}

struct StatusOptions {
  Remote remote;
  std::string id;
  std::string format = "table";
};

int RunStatus(StatusOptions& o) {
  std::int64_t id = 0;
  if (int code = ParseSweepId(o.id, id); code != kExitOk) return code;
  int code = kExitOk;
  auto stub = o.remote.Stub<v1::SweepService>(code);
  if (!stub) return code;
  v1::GetSweepRequest req;
  req.set_id(id);
  req.set_view(v1::SWEEP_VIEW_BASIC);  // the counts; the spec is not printed
  v1::GetSweepResponse resp;
  code = CallRemote(o.remote, 30, [&](grpc::ClientContext* ctx) { return stub->GetSweep(ctx, req, &resp); });
  if (code != kExitOk) return code;
  const v1::Sweep& s = resp.sweep();
  if (o.format == "json") {
    std::printf("%s\n", SweepToJson(s).dump(2).c_str());
  } else {
    std::printf("sweep %lld '%s': %s, %lld of %lld done, %lld leased, %lld queued, %lld failed\n",
                static_cast<long long>(s.id()), TerminalSafe(s.name()).c_str(), SweepStateName(s.state()),
                static_cast<long long>(s.done()), static_cast<long long>(s.total()),
                static_cast<long long>(s.leased()), static_cast<long long>(s.queued()),
                static_cast<long long>(s.failed()));
  }
  return kExitOk;
}

struct CancelOptions {
  Remote remote;
  std::string id;
};

int RunCancel(CancelOptions& o) {
  std::int64_t id = 0;
  if (int code = ParseSweepId(o.id, id); code != kExitOk) return code;
  int code = kExitOk;
  auto stub = o.remote.Stub<v1::SweepService>(code);
  if (!stub) return code;
  v1::CancelSweepRequest req;
  req.set_id(id);
  v1::CancelSweepResponse resp;
  code = CallRemote(o.remote, 30, [&](grpc::ClientContext* ctx) { return stub->CancelSweep(ctx, req, &resp); });
  if (code != kExitOk) return code;
  std::printf("sweep %lld %s: %lld of %lld trials were done\n", static_cast<long long>(id),
              SweepStateName(resp.sweep().state()), static_cast<long long>(resp.done_before_cancel()),
              static_cast<long long>(resp.sweep().total()));
  return kExitOk;
}

}  // namespace

void RegisterListCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ListOptions>();
  CLI::App* c = AddRemoteCommand(app, exit_code, "list", "List sweeps, newest first", o, RunList);
  c->add_option("--format", o->format, "table or json")->check(CLI::IsMember({"table", "json"}));
}

void RegisterStatusCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<StatusOptions>();
  CLI::App* c = AddRemoteCommand(app, exit_code, "status", "A sweep's state and counts", o, RunStatus);
  AddSweepIdArgument(*c, o->id);
  c->add_option("--format", o->format, "table or json")->check(CLI::IsMember({"table", "json"}));
}

void RegisterCancelCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<CancelOptions>();
  CLI::App* c = AddRemoteCommand(app, exit_code, "cancel",
                                 "Stop handing out a sweep's trials; says how many were done", o, RunCancel);
  AddSweepIdArgument(*c, o->id);
}

}  // namespace vigil::cli
