// `vigil results` and `vigil export`: what a sweep found. results asks
// vigild for its analysis (GetSweepResults: the same report `vigil analyze`
// makes of the export); export writes the stored trial table itself
// (StreamSweepCsv, client/remote.h), the input of pandas or `vigil analyze`.
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>

#include "client/cli_common.h"
#include "client/remote.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil::cli {
namespace {

struct ResultsOptions {
  Remote remote;
  std::string id;
  std::string format = "table";
  int bootstrap = 0;
  std::uint64_t seed = 0;
  std::string unit, aggregate;
};

int RunResults(ResultsOptions& o) {
  std::int64_t id = 0;
  if (int code = ParseSweepId(o.id, id); code != kExitOk) return code;
  if (o.format == "csv") {
    return Fail(Status::InvalidArgument(
        "--format csv: export the trials (vigil export) and run vigil analyze --format csv"));
  }
  int code = kExitOk;
  auto stub = o.remote.Stub<v1::SweepService>(code);
  if (!stub) return code;
  v1::GetSweepResultsRequest req;
  req.set_id(id);
  req.set_bootstrap(o.bootstrap);
  req.set_unit(o.unit);  // the server checks the pair (aggregate only with configuration)
  req.set_aggregate(o.aggregate);
  req.set_seed(o.seed);
  v1::GetSweepResultsResponse resp;
  code = CallRemote(o.remote, 300, [&](grpc::ClientContext* ctx) { return stub->GetSweepResults(ctx, req, &resp); });
  if (code != kExitOk) return code;
  if (resp.trials() == 0) {
    std::fprintf(stderr, "vigil: sweep %lld has no results yet\n", static_cast<long long>(id));
    return kExitFailure;
  }
  std::fputs((o.format == "json" ? resp.report_json() : resp.report_table()).c_str(), stdout);
  return kExitOk;
}

struct ExportOptions {
  Remote remote;
  std::string id, out;
};

int RunExport(ExportOptions& o) {
  std::int64_t id = 0;
  if (int code = ParseSweepId(o.id, id); code != kExitOk) return code;
  int code = kExitOk;
  auto stub = o.remote.Stub<v1::SweepService>(code);
  if (!stub) return code;
  // Written beside the target and renamed when whole: a broken stream
  // never leaves a short file that looks complete. The file is opened
  // only once the sweep is known, so an unknown id makes no file.
  const std::string part = o.out + ".part";
  std::FILE* f = nullptr;
  bool open_failed = false;
  long long rows = 0;
  grpc::Status st = StreamSweepCsv(*stub, o.remote, id, [&](std::string_view text) {
    if (!f && !open_failed) {
      f = std::fopen(part.c_str(), "w");
      open_failed = !f;
    }
    if (f) std::fwrite(text.data(), 1, text.size(), f);
  }, rows);
  if (open_failed) return Fail(Status::IoError("--out " + o.out + ": cannot write"));
  if (!f) return RpcFail(st);  // GetSweep failed: nothing was written
  const bool closed = std::fclose(f) == 0;
  if (!st.ok() || !closed || std::rename(part.c_str(), o.out.c_str()) != 0) {
    std::remove(part.c_str());
    return !st.ok() ? RpcFail(st) : Fail(Status::IoError("--out " + o.out + ": write failed"));
  }
  std::fprintf(stderr, "wrote %lld trials to %s\n", rows, o.out.c_str());
  return kExitOk;
}

}  // namespace

void RegisterResultsCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ResultsOptions>();
  CLI::App* c = AddRemoteCommand(app, exit_code, "results",
                                 "The aggregated results: Pareto front and knee per PM, tests", o, RunResults);
  AddSweepIdArgument(*c, o->id);
  c->add_option("--format", o->format, "table, json or csv")->check(CLI::IsMember({"table", "json", "csv"}));
  c->add_option("--bootstrap", o->bootstrap, "Bootstrap resamples (default: the server's, 10000)");
  c->add_option("--seed", o->seed, "Bootstrap seed (default 1)");
  c->add_option("--unit", o->unit, "trial (default) or configuration, as vigil analyze --unit")
      ->check(CLI::IsMember({"trial", "configuration"}));
  c->add_option("--aggregate", o->aggregate, "With --unit configuration: median (default) or mean")
      ->check(CLI::IsMember({"median", "mean"}));
}

void RegisterExportCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* c = AddRemoteCommand(app, exit_code, "export",
                                 "Write a sweep's trial table as CSV (pandas: pd.read_csv)", o, RunExport);
  AddSweepIdArgument(*c, o->id);
  c->add_option("--out", o->out, "CSV file to write")->required();
}

}  // namespace vigil::cli
