// `vigil submit` and `vigil watch`: a sweep handed to vigild
// (SweepService.CreateSweep), and its progress followed to its end
// (WatchSweep). They share a file because `submit --watch` is `watch`'s
// very loop, run on the new sweep's id.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "client/cli_common.h"
#include "client/remote.h"
#include "core/printable.h"
#include "proto/api_json.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil::cli {
namespace {

// One progress line: done/total, rate, ETA, failures, and `note` (why the
// line stands still).
void PrintProgress(const v1::SweepProgress& p, bool tty, const std::string& note = "") {
  const v1::Sweep& s = p.sweep();
  const double frac = s.total() ? static_cast<double>(s.done() + s.failed()) / s.total() : 1.0;
  const int width = 30;
  std::string bar(static_cast<std::size_t>(std::lround(frac * width)), '#');
  bar.resize(width, '.');
  char eta[32] = "-";
  if (p.eta_seconds() >= 0) std::snprintf(eta, sizeof eta, "%.0fs", p.eta_seconds());
  std::fprintf(stderr, "%s[%s] %lld/%lld  %.0f trials/s  ETA %s  failed %lld  %s%s%s%s", tty ? "\r" : "", bar.c_str(),
               static_cast<long long>(s.done()), static_cast<long long>(s.total()), p.trials_per_second(), eta,
               static_cast<long long>(s.failed()), SweepStateName(s.state()), note.empty() ? "" : "  ",
               note.c_str(), tty ? "\x1b[K" : "\n");
  std::fflush(stderr);
}

// Follows a sweep to its end, riding out restarts of vigild for up to
// `reconnect` of outage (Reconnect, client/remote.h); `reached`: vigild
// has answered this command already. Returns an exit code.
int Watch(v1::SweepService::Stub& stub, const Remote& remote, std::int64_t id, std::chrono::seconds reconnect,
          bool reached) {
  v1::WatchSweepRequest req;
  req.set_id(id);
  v1::SweepProgress p, last;
  last.mutable_sweep()->set_id(id);
  const bool tty = isatty(fileno(stderr));
  Reconnect again(reconnect, reached);
  for (;;) {
    auto ctx = remote.Ctx(0);
    auto reader = stub.WatchSweep(ctx.get(), req);
    while (reader->Read(&p)) {
      if (again.Heard() && !tty) {
        std::fprintf(stderr, "vigild is back after %.1f s\n", again.outage_seconds());
      }
      PrintProgress(p, tty);
      last = p;
    }
    const grpc::Status st = reader->Finish();
    if (st.ok()) break;
    // The line says so at the first failure (at each, on a terminal, where
    // it overwrites itself).
    const bool first = !again.out();
    if (!again.Retry(st)) {
      if (tty) std::fprintf(stderr, "\n");
      if (!again.gave_up()) return RpcFail(st);
      std::fprintf(stderr,
                   "vigil: vigild unreachable for %.0f s (--reconnect-timeout %lld): stopped watching sweep %lld; "
                   "the sweep itself goes on (%s)\n",
                   again.outage_seconds(), static_cast<long long>(reconnect.count()), static_cast<long long>(id),
                   TerminalSafe(st.error_message()).c_str());
      return kExitUnavailable;
    }
    char note[200];
    std::snprintf(note, sizeof note, "vigild unreachable, retrying… (%.0f s of %lld s, --reconnect-timeout; %s)",
                  again.outage_seconds(), static_cast<long long>(reconnect.count()), StatusCodeName(st.error_code()));
    if (tty || first) PrintProgress(last, tty, note);
  }
  if (tty) std::fprintf(stderr, "\n");
  return last.sweep().state() == v1::SWEEP_STATE_DONE ? kExitOk : kExitFailure;
}

void AddReconnectOption(CLI::App& cmd, int& seconds) {
  cmd.add_option("--reconnect-timeout", seconds,
                 "Seconds of vigild being unreachable (a restart) to ride out before giving up with exit 5; "
                 "0: give up at once")
      ->check(CLI::Range(0, 86400))
      ->capture_default_str();
}

struct SubmitOptions {
  Remote remote;
  std::string file, preset;
  bool watch = false, record = false;
  int reconnect = 300;
};

int RunSubmit(SubmitOptions& o) {
  if (o.file.empty() == o.preset.empty()) {
    return Fail(Status::InvalidArgument("give a spec file or --preset NAME (one of them)"));
  }
  v1::CreateSweepRequest req;
  if (!o.preset.empty()) {
    req.set_preset(o.preset);
  } else {
    std::ifstream in(o.file);
    if (!in) return Fail(Status::NotFound(o.file + ": cannot open"));
    std::stringstream ss;
    ss << in.rdbuf();
    req.set_spec_json(ss.str());
  }
  req.set_record_telemetry(o.record);
  int code = kExitOk;
  auto stub = o.remote.Stub<v1::SweepService>(code);
  if (!stub) return code;
  v1::CreateSweepResponse resp;
  code = CallRemote(o.remote, 120, [&](grpc::ClientContext* ctx) { return stub->CreateSweep(ctx, req, &resp); });
  if (code != kExitOk) return code;
  std::fprintf(stderr, "sweep '%s' submitted: %lld trials\n", TerminalSafe(resp.sweep().name()).c_str(),
               static_cast<long long>(resp.sweep().total()));
  if (o.watch) code = Watch(*stub, o.remote, resp.sweep().id(), std::chrono::seconds(o.reconnect), true);
  std::printf("%lld\n", static_cast<long long>(resp.sweep().id()));
  return code;
}

struct WatchOptions {
  Remote remote;
  std::string id;
  int reconnect = 300;
};

int RunWatch(WatchOptions& o) {
  std::int64_t id = 0;
  if (int code = ParseSweepId(o.id, id); code != kExitOk) return code;
  int code = kExitOk;
  auto stub = o.remote.Stub<v1::SweepService>(code);
  if (!stub) return code;
  return Watch(*stub, o.remote, id, std::chrono::seconds(o.reconnect), false);
}

}  // namespace

void RegisterSubmitCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<SubmitOptions>();
  CLI::App* c = AddRemoteCommand(app, exit_code, "submit",
                                 "Submit a sweep to vigild; prints its id alone on the last line", o, RunSubmit);
  c->add_option("spec", o->file, "Sweep spec JSON file");
  c->add_option("--preset", o->preset, "A built-in spec: paper, demo");
  c->add_flag("--watch", o->watch, "Show progress until the sweep ends");
  AddReconnectOption(*c, o->reconnect);
  c->add_flag("--record-telemetry", o->record, "Have workers stream every trial's telemetry");
}

void RegisterWatchCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<WatchOptions>();
  CLI::App* c = AddRemoteCommand(app, exit_code, "watch", "A progress bar until the sweep ends (exit 0 when done)",
                                 o, RunWatch);
  AddSweepIdArgument(*c, o->id);
  AddReconnectOption(*c, o->reconnect);
}

}  // namespace vigil::cli
