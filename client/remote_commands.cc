// The commands that talk to vigild over gRPC: submit, list, status, watch,
// results, export, cancel, trial, workers, maps. Each is a thin wrapper over one or
// two calls of proto/vigil/v1/vigil.proto; the server does the work.
// How they reach vigild (client/remote.h): --server, else VIGIL_SERVER,
// else 127.0.0.1:50051. A server that cannot be reached exits 5.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "client/cli_common.h"
#include "client/remote.h"
#include "core/printable.h"
#include "core/trial_table.h"
#include "proto/api_json.h"
#include "proto/rpc_credentials.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil::cli {
namespace {

// One progress line: done/total, rate, ETA, failures.
void PrintProgress(const v1::SweepProgress& p, bool tty) {
  const v1::Sweep& s = p.sweep();
  const double frac = s.total() ? static_cast<double>(s.done() + s.failed()) / s.total() : 1.0;
  const int width = 30;
  std::string bar(static_cast<std::size_t>(std::lround(frac * width)), '#');
  bar.resize(width, '.');
  char eta[32] = "-";
  if (p.eta_seconds() >= 0) std::snprintf(eta, sizeof eta, "%.0fs", p.eta_seconds());
  std::fprintf(stderr, "%s[%s] %lld/%lld  %.0f trials/s  ETA %s  failed %lld  %s%s", tty ? "\r" : "", bar.c_str(),
               static_cast<long long>(s.done()), static_cast<long long>(s.total()), p.trials_per_second(), eta,
               static_cast<long long>(s.failed()), SweepStateName(s.state()), tty ? "   " : "\n");
  std::fflush(stderr);
}

// Follows a sweep to its end; returns an exit code.
int Watch(v1::SweepService::Stub& stub, const Remote& remote, std::int64_t id) {
  auto ctx = remote.Ctx(0);
  v1::WatchSweepRequest req;
  req.set_id(id);
  auto reader = stub.WatchSweep(ctx.get(), req);
  v1::SweepProgress p;
  const bool tty = isatty(fileno(stderr));
  v1::Sweep last;
  while (reader->Read(&p)) {
    PrintProgress(p, tty);
    last = p.sweep();
  }
  if (tty) std::fprintf(stderr, "\n");
  grpc::Status st = reader->Finish();
  if (!st.ok()) return RpcFail(st);
  return last.state() == v1::SWEEP_STATE_DONE ? kExitOk : kExitFailure;
}

int ParseId(const std::string& text, std::int64_t& id) {
  try {
    std::size_t used = 0;
    id = std::stoll(text, &used);
    if (used == text.size() && id > 0) return kExitOk;
  } catch (const std::exception&) {
  }
  std::fprintf(stderr, "vigil: sweep id '%s' is not a positive integer\n", text.c_str());
  return kExitUsage;
}

}  // namespace

void RegisterRemoteCommands(CLI::App& app, int& exit_code) {
  // submit
  {
    struct O {
      Remote r;
      std::string file, preset;
      bool watch = false, record = false;
    };
    auto o = std::make_shared<O>();
    CLI::App* c = app.add_subcommand("submit", "Submit a sweep to vigild; prints its id alone on the last line");
    o->r.Add(*c);
    c->add_option("spec", o->file, "Sweep spec JSON file");
    c->add_option("--preset", o->preset, "A built-in spec: paper, demo");
    c->add_flag("--watch", o->watch, "Show progress until the sweep ends");
    c->add_flag("--record-telemetry", o->record, "Have workers stream every trial's telemetry");
    c->final_callback([o, &exit_code] {
      if (o->file.empty() == o->preset.empty()) {
        exit_code = Fail(Status::InvalidArgument("give a spec file or --preset NAME (one of them)"));
        return;
      }
      v1::CreateSweepRequest req;
      if (!o->preset.empty()) {
        req.set_preset(o->preset);
      } else {
        std::ifstream in(o->file);
        if (!in) {
          exit_code = Fail(Status::NotFound(o->file + ": cannot open"));
          return;
        }
        std::stringstream ss;
        ss << in.rdbuf();
        req.set_spec_json(ss.str());
      }
      req.set_record_telemetry(o->record);
      auto stub = o->r.Stub<v1::SweepService>(exit_code);
      if (!stub) return;
      v1::CreateSweepResponse resp;
      auto ctx = o->r.Ctx(120);
      grpc::Status st = stub->CreateSweep(ctx.get(), req, &resp);
      if (!st.ok()) {
        exit_code = RpcFail(st);
        return;
      }
      std::fprintf(stderr, "sweep '%s' submitted: %lld trials\n", TerminalSafe(resp.sweep().name()).c_str(),
                   static_cast<long long>(resp.sweep().total()));
      if (o->watch) exit_code = Watch(*stub, o->r, resp.sweep().id());
      std::printf("%lld\n", static_cast<long long>(resp.sweep().id()));
      if (!o->watch) exit_code = kExitOk;
    });
  }
  // list
  {
    auto r = std::make_shared<Remote>();
    auto format = std::make_shared<std::string>("table");
    CLI::App* c = app.add_subcommand("list", "List sweeps, newest first");
    r->Add(*c);
    c->add_option("--format", *format, "table or json")->check(CLI::IsMember({"table", "json"}));
    c->final_callback([r, format, &exit_code] {
      auto stub = r->Stub<v1::SweepService>(exit_code);
      if (!stub) return;
      nlohmann::json all = nlohmann::json::array();
      v1::ListSweepsRequest req;
      req.set_page_size(1000);
      if (*format == "table") std::printf("%6s  %-20s %-10s %9s %9s %7s\n", "id", "name", "state", "done", "total", "failed");
      for (;;) {
        v1::ListSweepsResponse resp;
        auto ctx = r->Ctx();
        grpc::Status st = stub->ListSweeps(ctx.get(), req, &resp);
        if (!st.ok()) {
          exit_code = RpcFail(st);
          return;
        }
        for (const v1::Sweep& s : resp.sweeps()) {
          if (*format == "json") {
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
      if (*format == "json") std::printf("%s\n", all.dump(2).c_str());
      exit_code = kExitOk;
    });
  }
  // status
  {
    struct O {
      Remote r;
      std::string id;
      std::string format = "table";
    };
    auto o = std::make_shared<O>();
    CLI::App* c = app.add_subcommand("status", "A sweep's state and counts");
    o->r.Add(*c);
    c->add_option("id", o->id, "Sweep id")->required();
    c->add_option("--format", o->format, "table or json")->check(CLI::IsMember({"table", "json"}));
    c->final_callback([o, &exit_code] {
      std::int64_t id = 0;
      if ((exit_code = ParseId(o->id, id)) != kExitOk) return;
      auto stub = o->r.Stub<v1::SweepService>(exit_code);
      if (!stub) return;
      v1::GetSweepRequest req;
      req.set_id(id);
      req.set_view(v1::SWEEP_VIEW_BASIC);  // the counts; the spec is not printed
      v1::GetSweepResponse resp;
      auto ctx = o->r.Ctx();
      grpc::Status st = stub->GetSweep(ctx.get(), req, &resp);
      if (!st.ok()) {
        exit_code = RpcFail(st);
        return;
      }
      const v1::Sweep& s = resp.sweep();
      if (o->format == "json") {
        std::printf("%s\n", SweepToJson(s).dump(2).c_str());
      } else {
        std::printf("sweep %lld '%s': %s, %lld of %lld done, %lld leased, %lld queued, %lld failed\n",
                    static_cast<long long>(s.id()), TerminalSafe(s.name()).c_str(), SweepStateName(s.state()),
                    static_cast<long long>(s.done()), static_cast<long long>(s.total()),
                    static_cast<long long>(s.leased()), static_cast<long long>(s.queued()),
                    static_cast<long long>(s.failed()));
      }
      exit_code = kExitOk;
    });
  }
  // watch
  {
    struct O {
      Remote r;
      std::string id;
    };
    auto o = std::make_shared<O>();
    CLI::App* c = app.add_subcommand("watch", "A progress bar until the sweep ends (exit 0 when done)");
    o->r.Add(*c);
    c->add_option("id", o->id, "Sweep id")->required();
    c->final_callback([o, &exit_code] {
      std::int64_t id = 0;
      if ((exit_code = ParseId(o->id, id)) != kExitOk) return;
      auto stub = o->r.Stub<v1::SweepService>(exit_code);
      if (!stub) return;
      exit_code = Watch(*stub, o->r, id);
    });
  }
  // results
  {
    struct O {
      Remote r;
      std::string id;
      std::string format = "table";
      int bootstrap = 0;
      std::uint64_t seed = 0;
      std::string unit, aggregate;
    };
    auto o = std::make_shared<O>();
    CLI::App* c = app.add_subcommand("results", "The aggregated results: Pareto front and knee per PM, tests");
    o->r.Add(*c);
    c->add_option("id", o->id, "Sweep id")->required();
    c->add_option("--format", o->format, "table, json or csv")->check(CLI::IsMember({"table", "json", "csv"}));
    c->add_option("--bootstrap", o->bootstrap, "Bootstrap resamples (default: the server's, 10000)");
    c->add_option("--seed", o->seed, "Bootstrap seed (default 1)");
    c->add_option("--unit", o->unit, "trial (default) or configuration, as vigil analyze --unit")
        ->check(CLI::IsMember({"trial", "configuration"}));
    c->add_option("--aggregate", o->aggregate, "With --unit configuration: median (default) or mean")
        ->check(CLI::IsMember({"median", "mean"}));
    c->final_callback([o, &exit_code] {
      std::int64_t id = 0;
      if ((exit_code = ParseId(o->id, id)) != kExitOk) return;
      if (o->format == "csv") {
        exit_code = Fail(Status::InvalidArgument(
            "--format csv: export the trials (vigil export) and run vigil analyze --format csv"));
        return;
      }
      auto stub = o->r.Stub<v1::SweepService>(exit_code);
      if (!stub) return;
      v1::GetSweepResultsRequest req;
      req.set_id(id);
      req.set_bootstrap(o->bootstrap);
      req.set_unit(o->unit);  // the server checks the pair (aggregate only with configuration)
      req.set_aggregate(o->aggregate);
      req.set_seed(o->seed);
      v1::GetSweepResultsResponse resp;
      auto ctx = o->r.Ctx(300);
      grpc::Status st = stub->GetSweepResults(ctx.get(), req, &resp);
      if (!st.ok()) {
        exit_code = RpcFail(st);
        return;
      }
      if (resp.trials() == 0) {
        std::fprintf(stderr, "vigil: sweep %lld has no results yet\n", static_cast<long long>(id));
        exit_code = kExitFailure;
        return;
      }
      std::fputs((o->format == "json" ? resp.report_json() : resp.report_table()).c_str(), stdout);
      exit_code = kExitOk;
    });
  }
  // export
  {
    struct O {
      Remote r;
      std::string id, out;
    };
    auto o = std::make_shared<O>();
    CLI::App* c = app.add_subcommand("export", "Write a sweep's trial table as CSV (pandas: pd.read_csv)");
    o->r.Add(*c);
    c->add_option("id", o->id, "Sweep id")->required();
    c->add_option("--out", o->out, "CSV file to write")->required();
    c->final_callback([o, &exit_code] {
      std::int64_t id = 0;
      if ((exit_code = ParseId(o->id, id)) != kExitOk) return;
      auto stub = o->r.Stub<v1::SweepService>(exit_code);
      if (!stub) return;
      // Written beside the target and renamed when whole: a broken stream
      // never leaves a short file that looks complete. The file is opened
      // only once the sweep is known, so an unknown id makes no file.
      const std::string part = o->out + ".part";
      std::FILE* f = nullptr;
      bool open_failed = false;
      long long rows = 0;
      grpc::Status st = StreamSweepCsv(*stub, o->r, id, [&](std::string_view text) {
        if (!f && !open_failed) {
          f = std::fopen(part.c_str(), "w");
          open_failed = !f;
        }
        if (f) std::fwrite(text.data(), 1, text.size(), f);
      }, rows);
      if (open_failed) {
        exit_code = Fail(Status::IoError("--out " + o->out + ": cannot write"));
        return;
      }
      if (!f) {  // GetSweep failed: nothing was written
        exit_code = RpcFail(st);
        return;
      }
      const bool closed = std::fclose(f) == 0;
      if (!st.ok() || !closed || std::rename(part.c_str(), o->out.c_str()) != 0) {
        std::remove(part.c_str());
        exit_code = !st.ok() ? RpcFail(st) : Fail(Status::IoError("--out " + o->out + ": write failed"));
        return;
      }
      std::fprintf(stderr, "wrote %lld trials to %s\n", rows, o->out.c_str());
      exit_code = kExitOk;
    });
  }
  // cancel
  {
    struct O {
      Remote r;
      std::string id;
    };
    auto o = std::make_shared<O>();
    CLI::App* c = app.add_subcommand("cancel", "Stop handing out a sweep's trials; says how many were done");
    o->r.Add(*c);
    c->add_option("id", o->id, "Sweep id")->required();
    c->final_callback([o, &exit_code] {
      std::int64_t id = 0;
      if ((exit_code = ParseId(o->id, id)) != kExitOk) return;
      auto stub = o->r.Stub<v1::SweepService>(exit_code);
      if (!stub) return;
      v1::CancelSweepRequest req;
      req.set_id(id);
      v1::CancelSweepResponse resp;
      auto ctx = o->r.Ctx();
      grpc::Status st = stub->CancelSweep(ctx.get(), req, &resp);
      if (!st.ok()) {
        exit_code = RpcFail(st);
        return;
      }
      std::printf("sweep %lld %s: %lld of %lld trials were done\n", static_cast<long long>(id),
                  SweepStateName(resp.sweep().state()), static_cast<long long>(resp.done_before_cancel()),
                  static_cast<long long>(resp.sweep().total()));
      exit_code = kExitOk;
    });
  }
  // trial
  {
    struct O {
      Remote r;
      std::string id;
      std::int64_t index = 0;
      bool follow = false;
      bool replay = false;
    };
    auto o = std::make_shared<O>();
    CLI::App* c = app.add_subcommand(
        "trial", "One trial's state and outcome; --follow streams its live telemetry, --replay re-runs a done one");
    o->r.Add(*c);
    c->add_option("sweep", o->id, "Sweep id")->required();
    c->add_option("index", o->index, "Trial index in the sweep")->required();
    c->add_flag("--follow", o->follow, "Print telemetry frames (NDJSON) while the trial runs");
    c->add_flag("--replay", o->replay,
                "Have vigild re-run the done trial: every frame (NDJSON), then the outcome beside the stored one; "
                "exit 1 if they differ")
        ->excludes("--follow");
    c->final_callback([o, &exit_code] {
      std::int64_t id = 0;
      if ((exit_code = ParseId(o->id, id)) != kExitOk) return;
      auto stub = o->r.Stub<v1::TrialService>(exit_code);
      if (!stub) return;
      if (o->replay) {
        auto ctx = o->r.Ctx(0);
        v1::ReplayTrialRequest req;
        req.set_sweep_id(id);
        req.set_index(o->index);
        auto reader = stub->ReplayTrial(ctx.get(), req);
        v1::ReplayEvent e;
        bool match = false, outcome = false;
        while (reader->Read(&e)) {
          if (e.has_frame()) {
            std::printf("%s\n", FrameToJson(e.frame()).dump().c_str());
          } else if (e.has_outcome()) {
            outcome = true;
            match = e.outcome().match();
            nlohmann::json j = {{"match", match},
                                {"stored", e.outcome().stored().csv_line()},
                                {"replayed", e.outcome().replayed().csv_line()}};
            std::printf("%s\n", j.dump().c_str());
          }
        }
        grpc::Status st = reader->Finish();
        if (!st.ok()) {
          exit_code = RpcFail(st);
          return;
        }
        if (outcome && !match) std::fprintf(stderr, "vigil: the replay's outcome differs from the stored one\n");
        exit_code = outcome && match ? kExitOk : kExitFailure;
        return;
      }
      if (o->follow) {
        auto ctx = o->r.Ctx(0);
        v1::WatchTrialRequest req;
        req.set_sweep_id(id);
        req.set_index(o->index);
        auto reader = stub->WatchTrial(ctx.get(), req);
        v1::TelemetryFrame f;
        long long frames = 0;
        while (reader->Read(&f)) {
          std::printf("%s\n", FrameToJson(f).dump().c_str());
          std::fflush(stdout);
          ++frames;
        }
        grpc::Status st = reader->Finish();
        if (!st.ok()) {
          exit_code = RpcFail(st);
          return;
        }
        exit_code = frames > 0 ? kExitOk : kExitFailure;
        return;
      }
      v1::GetTrialRequest req;
      req.set_sweep_id(id);
      req.set_index(o->index);
      v1::GetTrialResponse resp;
      auto ctx = o->r.Ctx();
      grpc::Status st = stub->GetTrial(ctx.get(), req, &resp);
      if (!st.ok()) {
        exit_code = RpcFail(st);
        return;
      }
      nlohmann::json j = {{"state", v1::TrialState_Name(resp.state())},
                          {"attempts", resp.attempts()},
                          {"params", nlohmann::json::parse(resp.params_json(), nullptr, false)}};
      if (!resp.last_error().empty()) j["last_error"] = resp.last_error();
      if (resp.has_result()) {
        j["idleness"] = resp.result().idleness();
        j["ttf"] = resp.result().ttf();
        j["found"] = resp.result().found();
      }
      std::printf("%s\n", j.dump(2).c_str());
      exit_code = kExitOk;
    });
  }
  // workers
  {
    struct O {
      Remote r;
      std::string format = "table";
    };
    auto o = std::make_shared<O>();
    CLI::App* c = app.add_subcommand(
        "workers", "The workers vigild knows, most recently heard first: threads, rate, last heard, health");
    o->r.Add(*c);
    c->add_option("--format", o->format, "table or json")->check(CLI::IsMember({"table", "json"}));
    c->final_callback([o, &exit_code] {
      auto stub = o->r.Stub<v1::WorkerService>(exit_code);
      if (!stub) return;
      v1::ListWorkersRequest req;
      v1::ListWorkersResponse resp;
      auto ctx = o->r.Ctx();
      grpc::Status st = stub->ListWorkers(ctx.get(), req, &resp);
      if (!st.ok()) {
        exit_code = RpcFail(st);
        return;
      }
      if (o->format == "json") {
        nlohmann::json all = nlohmann::json::array();
        for (const v1::WorkerInfo& w : resp.workers()) all.push_back(WorkerToJson(w));
        std::printf("%s\n", all.dump(2).c_str());
        exit_code = kExitOk;
        return;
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
        if (!w.healthy()) {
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
      exit_code = kExitOk;
    });
  }
  // maps: the server's, or with --local this machine's map path
  {
    struct O {
      Remote r;
      MapPathOptions path;
      bool local = false;
      std::string format = "table";
    };
    auto o = std::make_shared<O>();
    CLI::App* c = app.add_subcommand(
        "maps", "The maps vigild can run, with their sources; --local: list and validate this machine's map path");
    o->r.Add(*c);
    c->add_flag("--local", o->local, "List, load and validate the maps on the local map path instead");
    o->path.Add(*c);
    c->add_option("--format", o->format, "table or json")->check(CLI::IsMember({"table", "json"}));
    c->final_callback([o, &exit_code] {
      if (o->local || !o->path.dirs.empty()) {
        exit_code = RunLocalMaps(o->path, o->format);
        return;
      }
      auto stub = o->r.Stub<v1::MapService>(exit_code);
      if (!stub) return;
      v1::ListMapsRequest req;
      v1::ListMapsResponse resp;
      auto ctx = o->r.Ctx();
      grpc::Status st = stub->ListMaps(ctx.get(), req, &resp);
      if (!st.ok()) {
        exit_code = RpcFail(st);
        return;
      }
      if (o->format == "json") {
        nlohmann::json all = nlohmann::json::array();
        for (const v1::MapInfo& m : resp.maps()) all.push_back(MapToJson(m));
        std::printf("%s\n", all.dump(2).c_str());
        exit_code = kExitOk;
        return;
      }
      for (const v1::MapInfo& m : resp.maps()) {
        if (!m.error().empty()) {
          std::printf("%-14s invalid: %s\n", TerminalSafe(m.name()).c_str(), TerminalSafe(m.error(), true).c_str());
          continue;
        }
        std::string sources;
        for (const auto& s : m.sources()) sources += (sources.empty() ? "" : ", ") + s.name();
        std::printf("%-14s %5.1f x %5.1f m %4d nodes  %s\n", m.name().c_str(), m.width_m(), m.height_m(), m.nodes(),
                    sources.c_str());
      }
      exit_code = kExitOk;
    });
  }
}

}  // namespace vigil::cli
