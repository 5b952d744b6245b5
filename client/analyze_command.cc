// `vigil analyze TRIALS.csv`: the paper's analysis of any trial table —
// from `vigil sweep run`, `vigil export`, or another machine.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include "client/cli_common.h"
#include "core/analysis.h"
#include "core/trial_table.h"
#include "report/analysis_report.h"

namespace vigil::cli {
namespace {

struct AnalyzeOptions {
  std::string file;
  std::string format = "table";
  std::string unit = "trial", aggregate;
  AnalysisOptions analysis;
};

int RunAnalyze(AnalyzeOptions o) {
  o.analysis.unit = o.unit == "configuration" ? AnalysisUnit::kConfiguration : AnalysisUnit::kTrial;
  // Aggregating repeats means nothing when every trial is its own value;
  // accepting it silently would let a user believe they had changed something.
  if (!o.aggregate.empty() && o.analysis.unit != AnalysisUnit::kConfiguration) {
    return Fail(Status::InvalidArgument("--aggregate " + o.aggregate + ": only with --unit configuration"));
  }
  o.analysis.aggregate = o.aggregate == "mean" ? Aggregate::kMean : Aggregate::kMedian;
  std::ifstream in(o.file, std::ios::binary);
  if (!in) return Fail(Status::NotFound(o.file + ": cannot open"));
  std::stringstream ss;
  ss << in.rdbuf();
  auto rows = ParseTrialCsv(ss.str(), o.file);
  if (!rows.ok()) return Fail(rows.status());
  if (rows->empty()) return Fail(Status::InvalidArgument(o.file + ": no trials"));
  const AnalysisReport report = Analyze(rows.value(), o.analysis);
  const std::string text =
      o.format == "json" ? ReportJson(report) : o.format == "csv" ? ReportCsv(report) : ReportTable(report);
  std::fputs(text.c_str(), stdout);
  return kExitOk;
}

}  // namespace

void RegisterAnalyzeCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<AnalyzeOptions>();
  CLI::App* cmd = app.add_subcommand("analyze", "Pareto front, knee, bootstrap and tests of a trial CSV");
  cmd->add_option("trials", o->file, "Trial table (CSV with map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found)")
      ->required();
  cmd->add_option("--format", o->format, "table, json or csv")->check(CLI::IsMember({"table", "json", "csv"}))->capture_default_str();
  cmd->add_option("--bootstrap", o->analysis.bootstrap, "Bootstrap resamples (0: none)")
      ->check(CLI::Range(0, 1000000))->capture_default_str();
  cmd->add_option("--unit", o->unit,
                  "What one value is: trial (every trial) or configuration (each configuration's repeats "
                  "aggregated first; see docs/STATISTICS.md)")
      ->check(CLI::IsMember({"trial", "configuration"}))
      ->capture_default_str();
  cmd->add_option("--aggregate", o->aggregate, "With --unit configuration: median (default) or mean of the repeats")
      ->check(CLI::IsMember({"median", "mean"}));
  cmd->add_option("--seed", o->analysis.seed, "Bootstrap seed")->capture_default_str();
  cmd->add_option("--threads", o->analysis.threads, "Threads for the bootstrap (default: the machine's cores)");
  cmd->final_callback([o, &exit_code] { exit_code = RunAnalyze(*o); });
}

}  // namespace vigil::cli
