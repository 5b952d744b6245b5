// `vigil report TRIALS.csv --out DIR` and `vigil report --sweep ID --out DIR`:
// the reproduction report (report/reproduction_report.h) of a trial table,
// read from a file or fetched from vigild the way `vigil export` fetches it,
// so both give the same page for the same trials.
//
// It writes DIR/index.html (self-contained) and DIR/comparison.json (the
// table for programs). Both are written beside their names and renamed only
// when both are whole, so a failed run never leaves a report that looks
// complete. Tables of several patrol strategies, or of static roles beside
// another role policy, also get their studies' pages (patrol.*, adaptive.*).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "client/cli_common.h"
#include "client/remote.h"
#include "core/printable.h"
#include "core/trial_table.h"
#include "report/adaptive_study.h"
#include "report/paper_claims.h"
#include "report/patrol_study.h"
#include "report/reproduction_report.h"

namespace vigil::cli {
namespace {

struct ReportOptions {
  Remote remote;
  std::string file, sweep, out, paper;
  ReproductionOptions report;
};

Status WriteFile(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return Status::IoError("--out: cannot write " + path);
  f << text;
  f.close();
  if (!f) return Status::IoError("--out: write failed: " + path);
  return Status::Ok();
}

Result<std::string> ReadFile(const std::string& path, const std::string& option) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound(option + path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A table of two or more patrol strategies also gets the patrol study
// (report/patrol_study.h): patrol.html and patrol.json beside the others.
int WritePatrolStudy(const std::string& csv, const std::string& source, const ReportOptions& o,
                     const std::filesystem::path& dir) {
  PatrolStudyOptions po;
  po.bootstrap = o.report.bootstrap;
  po.seed = o.report.seed;
  po.threads = o.report.threads;
  po.source = source;
  auto study = StudyPatrol(csv, po);
  if (!study.ok()) return Fail(study.status());
  const std::string html = (dir / "patrol.html").string(), json = (dir / "patrol.json").string();
  if (Status s = WriteFile(json, PatrolStudyJson(study.value())); !s.ok()) return Fail(s);
  if (Status s = WriteFile(html, BuildPatrolStudyPage(study.value())); !s.ok()) return Fail(s);
  std::printf("wrote %s and %s: the patrol study of %zu strategies\n", TerminalSafe(html).c_str(),
              TerminalSafe(json).c_str(), study.value().strategies.size());
  return kExitOk;
}

// A table of static trials beside another role policy's also gets the
// adaptive-roles study (report/adaptive_study.h): adaptive.html and
// adaptive.json.
int WriteAdaptiveStudy(std::span<const TrialRow> rows, const std::string& source, const ReportOptions& o,
                       const std::filesystem::path& dir) {
  AdaptiveStudyOptions ao;
  ao.bootstrap = o.report.bootstrap;
  ao.seed = o.report.seed;
  ao.threads = o.report.threads;
  ao.source = source;
  const AdaptiveStudy study = StudyAdaptive(rows, ao);
  const std::string html = (dir / "adaptive.html").string(), json = (dir / "adaptive.json").string();
  if (Status s = WriteFile(json, AdaptiveStudyJson(study)); !s.ok()) return Fail(s);
  if (Status s = WriteFile(html, BuildAdaptiveStudyPage(study)); !s.ok()) return Fail(s);
  std::printf("wrote %s and %s: the adaptive-roles study of %zu policies beside static\n", TerminalSafe(html).c_str(),
              TerminalSafe(json).c_str(), study.policies.size());
  return kExitOk;
}

int RunReport(ReportOptions& o) {
  if (o.file.empty() == o.sweep.empty()) {
    return Fail(Status::InvalidArgument("give a trial CSV or --sweep ID (one of them)"));
  }
  // The paper's numbers first: a bad --paper file is refused before any
  // work or any file.
  std::string paper_text(BuiltinPaperNumbersJson());
  std::string paper_source = "report/paper-numbers.json (built in)";
  if (!o.paper.empty()) {
    auto text = ReadFile(o.paper, "--paper ");
    if (!text.ok()) return Fail(text.status());
    paper_text = std::move(text.value());
    paper_source = o.paper;
  }
  auto paper = ParsePaperNumbers(paper_text, paper_source);
  if (!paper.ok()) return Fail(paper.status());

  std::string csv, source;
  if (!o.file.empty()) {
    auto text = ReadFile(o.file, "");
    if (!text.ok()) return Fail(text.status());
    csv = std::move(text.value());
    source = o.file;
  } else {
    std::int64_t id = 0;
    try {
      std::size_t used = 0;
      id = std::stoll(o.sweep, &used);
      if (used != o.sweep.size() || id <= 0) id = 0;
    } catch (const std::exception&) {
      id = 0;
    }
    if (id <= 0) return Fail(Status::InvalidArgument("--sweep: '" + o.sweep + "' is not a positive integer"));
    int exit_code = kExitOk;
    auto stub = o.remote.Stub<v1::SweepService>(exit_code);
    if (!stub) return exit_code;
    long long rows = 0;
    grpc::Status st = StreamSweepCsv(*stub, o.remote, id, [&](std::string_view t) { csv.append(t); }, rows);
    if (!st.ok()) return RpcFail(st);
    source = "sweep " + o.sweep;
  }
  auto rows = ParseTrialCsv(csv, source);
  if (!rows.ok()) return Fail(rows.status());
  if (rows->empty()) return Fail(Status::InvalidArgument(source + ": no trials"));

  o.report.source = source;
  const Reproduction rep = BuildReproduction(rows.value(), paper.value(), o.report);

  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) return Fail(Status::IoError("--out " + o.out + ": cannot make the folder: " + ec.message()));
  const std::filesystem::path dir(o.out);
  const std::string html = (dir / "index.html").string(), json = (dir / "comparison.json").string();
  for (const auto& [path, text] : {std::pair{html, &rep.html}, std::pair{json, &rep.json}}) {
    if (Status s = WriteFile(path + ".part", *text); !s.ok()) {
      std::filesystem::remove(html + ".part", ec);
      std::filesystem::remove(json + ".part", ec);
      return Fail(s);
    }
  }
  std::filesystem::rename(json + ".part", json, ec);
  if (!ec) std::filesystem::rename(html + ".part", html, ec);
  if (ec) return Fail(Status::IoError("--out " + o.out + ": " + ec.message()));
  std::printf("wrote %s and %s: %d trials; the paper's numbers over 3 units: %d agree, %d differ, %d n/a\n",
              TerminalSafe(html).c_str(), TerminalSafe(json).c_str(), static_cast<int>(rows->size()), rep.agrees, rep.differs, rep.not_available);
  auto strategies = CountPatrolStrategies(csv, source);
  if (!strategies.ok()) return Fail(strategies.status());
  if (strategies.value() >= 2) {
    if (const int rc = WritePatrolStudy(csv, source, o, dir); rc != kExitOk) return rc;
  }
  if (HasAdaptiveStudy(rows.value())) return WriteAdaptiveStudy(rows.value(), source, o, dir);
  return kExitOk;
}

}  // namespace

void RegisterReportCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report", "The reproduction report: the paper's figures and every number of its section 3 beside vigil's (HTML)");
  cmd->add_option("trials", o->file, "Trial table (CSV, as vigil sweep run or vigil export write it)");
  cmd->add_option("--sweep", o->sweep, "Or: fetch the trials of this sweep from vigild (as vigil export)");
  cmd->add_option("--out", o->out, "Folder to write index.html and comparison.json into (made if missing)")->required();
  cmd->add_option("--paper", o->paper, "The paper's numbers (default: report/paper-numbers.json, built in)");
  cmd->add_option("--bootstrap", o->report.bootstrap, "Bootstrap resamples (0: none; the paper's 10000)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  cmd->add_option("--seed", o->report.seed, "Bootstrap seed")->capture_default_str();
  cmd->add_option("--threads", o->report.threads, "Threads for the bootstrap (default: the machine's cores)");
  o->remote.Add(*cmd);
  cmd->final_callback([o, &exit_code] { exit_code = RunReport(*o); });
}

}  // namespace vigil::cli
