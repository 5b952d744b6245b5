// `vigil sweep expand` and `vigil sweep run`: a sweep spec (a file or a
// preset) expanded into trials, and run on this machine without a server —
// the offline twin of submitting it to vigild.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "client/cli_common.h"
#include "core/printable.h"
#include "core/role_policy.h"
#include "core/sweep_spec.h"
#include "core/trial_table.h"
#include "core/world_cache.h"

namespace vigil::cli {
namespace {

struct SpecSource {
  std::string file;
  std::string preset;
  void Add(CLI::App& cmd) {
    cmd.add_option("spec", file, "Sweep spec JSON file");
    cmd.add_option("--preset", preset, "A built-in spec: paper, demo");
  }
};

Result<SweepSpec> LoadSpec(const SpecSource& s, const MapCatalog& catalog) {
  std::string text;
  std::string name;
  if (!s.preset.empty() == !s.file.empty()) {
    return Status::InvalidArgument("give a spec file or --preset NAME (one of them)");
  }
  if (!s.preset.empty()) {
    auto preset = PresetSpecJson(s.preset);
    if (!preset) {
      std::string names;
      for (const auto& n : PresetNames()) names += (names.empty() ? "" : ", ") + n;
      return Status::NotFound("--preset: unknown preset '" + s.preset + "' (known: " + names + ")");
    }
    text = *preset;
    name = "preset " + s.preset;
  } else {
    std::ifstream in(s.file);
    if (!in) return Status::NotFound(s.file + ": cannot open");
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
    name = s.file;
  }
  MapSourcesLookup lookup = [&catalog](const std::string& map) -> std::optional<std::vector<std::string>> {
    auto b = catalog.Load(map);
    if (!b.ok()) return std::nullopt;
    std::vector<std::string> names;
    for (const SignalSource& src : b.value()->sources()) names.push_back(src.name);
    return names;
  };
  auto spec = ParseSweepSpec(text, lookup);
  if (!spec.ok()) {
    // One error per line, each prefixed with the spec's name.
    std::string msg, line;
    std::istringstream lines(spec.status().message());
    while (std::getline(lines, line)) msg += (msg.empty() ? "" : "\n") + name + ": " + line;
    return Status::InvalidArgument(msg);
  }
  return spec;
}

struct ExpandOptions {
  MapPathOptions path;
  SpecSource spec;
  int samples = 3;
};

int RunExpand(const ExpandOptions& o) {
  auto spec = LoadSpec(o.spec, o.path.Catalog());
  if (!spec.ok()) return Fail(spec.status());
  const SweepPlan plan(spec.value());
  std::printf("sweep '%s': %llu trials\n", TerminalSafe(plan.spec().name).c_str(), static_cast<unsigned long long>(plan.size()));
  std::printf("%-14s %5s %9s\n", "map", "n", "trials");
  for (const auto& b : plan.blocks()) {
    std::printf("%-14s %5d %9llu\n", TerminalSafe(b.map).c_str(), b.n, static_cast<unsigned long long>(b.count));
  }
  if (!plan.spec().variants.empty()) {
    std::printf("%-7s %9s  %s\n", "variant", "trials", "parameters");
    for (std::size_t v = 0; v < plan.spec().variants.size(); ++v) {
      std::printf("%-7zu %9llu  %s\n", v, static_cast<unsigned long long>(plan.VariantSize(v)),
                  TerminalSafe(VariantLabel(plan.spec().variants[v])).c_str());
    }
  }
  if (o.samples > 0 && plan.size() > 0) {
    std::printf("sample trials:\n");
    const std::uint64_t step = std::max<std::uint64_t>(1, plan.size() / o.samples);
    for (std::uint64_t i = 0, shown = 0; i < plan.size() && shown < static_cast<std::uint64_t>(o.samples);
         i += step, ++shown) {
      const SweepTrial t = plan.Trial(i);
      // With variants, the role policy and its parameters too (RoleConfigOf).
      const std::string roles = plan.spec().variants.empty()
                                    ? ""
                                    : " roles=" + t.params.roles +
                                          (RoleConfigOf(t.params).empty() ? "" : " " + RoleConfigOf(t.params));
      std::printf("  #%llu map=%s n=%d k=%d algorithm=%s comm_range=%s pm=%s source=%s%s repeat=%d seed=%llu\n",
                  static_cast<unsigned long long>(i), TerminalSafe(t.params.map).c_str(), t.params.n, t.params.k,
                  TerminalSafe(t.params.algorithm).c_str(), FormatTrialParam(t.params, "comm_range").c_str(),
                  t.params.pm ? "true" : "false", TerminalSafe(t.params.source).c_str(), TerminalSafe(roles).c_str(),
                  t.repeat, static_cast<unsigned long long>(t.params.seed));
    }
  }
  return kExitOk;
}

struct RunOptions {
  MapPathOptions path;
  SpecSource spec;
  std::string out;
  int threads = 0;
  std::uint64_t sample = 0;
  bool quiet = false;
};

int RunSweep(const RunOptions& o) {
  const MapCatalog catalog = o.path.Catalog();
  auto spec = LoadSpec(o.spec, catalog);
  if (!spec.ok()) return Fail(spec.status());
  const SweepPlan plan(spec.value());
  // --sample N: every (size / N)-th trial, a systematic sample that keeps
  // every part of the grid in proportion.
  std::vector<std::uint64_t> indices;
  if (o.sample > 0 && o.sample < plan.size()) {
    for (std::uint64_t q = 0; q < o.sample; ++q) indices.push_back(q * plan.size() / o.sample);
  } else {
    indices.resize(plan.size());
    for (std::uint64_t i = 0; i < plan.size(); ++i) indices[i] = i;
  }
  std::FILE* out = std::fopen(o.out.c_str(), "w");
  if (!out) return Fail(Status::IoError("--out " + o.out + ": cannot write"));
  WorldCache worlds([&catalog](const std::string& m) { return catalog.Load(m); });
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::string> lines(indices.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<bool> failed{false};
  std::string error;
  std::mutex error_mu;
  const auto t0 = std::chrono::steady_clock::now();
  auto work = [&] {
    for (std::size_t q; !failed && (q = next++) < indices.size();) {
      const SweepTrial t = plan.Trial(indices[q]);
      auto world = worlds.Get(t.params);
      Result<TrialResult> r = world.ok() ? RunTrial(*world.value(), t.params) : Result<TrialResult>(world.status());
      if (!r.ok()) {
        std::lock_guard lock(error_mu);
        error = "trial " + std::to_string(t.index) + ": " + r.status().message();
        failed = true;
        return;
      }
      // The map's content hash: the same files give vigild's workers the
      // same hash, so this table equals the service's row for row.
      lines[q] = TrialCsvLine(t.index, t.params, t.repeat, r.value(), world.value()->bundle().sha256());
      ++done;
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(work);
  while (!o.quiet && done < indices.size() && !failed) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "\r%zu / %zu trials, %.0f trials/s   ", done.load(), indices.size(), done / std::max(s, 1e-9));
  }
  for (auto& th : pool) th.join();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (failed) {
    std::fclose(out);
    return Fail(Status::InvalidArgument(error));
  }
  std::fputs(TrialCsvHeader().c_str(), out);
  for (const std::string& l : lines) std::fputs(l.c_str(), out);
  if (std::fclose(out) != 0) return Fail(Status::IoError("--out " + o.out + ": write failed"));
  if (!o.quiet) std::fprintf(stderr, "\n");
  std::printf("ran %zu trials of sweep '%s' in %.1f s on %d threads (%.0f trials/s); wrote %s\n", indices.size(),
              TerminalSafe(plan.spec().name).c_str(), s, threads, indices.size() / std::max(s, 1e-9),
              TerminalSafe(o.out).c_str());
  return kExitOk;
}

}  // namespace

void RegisterSweepCommand(CLI::App& app, int& exit_code) {
  CLI::App* sweep = app.add_subcommand("sweep", "Expand or run a sweep spec locally");
  sweep->require_subcommand(1);

  auto preset = std::make_shared<std::string>();
  CLI::App* show = sweep->add_subcommand("preset", "Print a built-in spec's JSON (a starting point for your own)");
  show->add_option("name", *preset, "paper or demo")->required();
  show->final_callback([preset, &exit_code] {
    auto text = PresetSpecJson(*preset);
    if (!text) {
      exit_code = Fail(Status::NotFound("unknown preset '" + *preset + "' (known: paper, demo)"));
      return;
    }
    std::printf("%s\n", text->c_str());
    exit_code = kExitOk;
  });

  auto e = std::make_shared<ExpandOptions>();
  CLI::App* expand = sweep->add_subcommand("expand", "Validate a spec and print its trial count and sample trials");
  e->path.Add(*expand);
  e->spec.Add(*expand);
  expand->add_option("--samples", e->samples, "How many sample trials to print")->capture_default_str();
  expand->final_callback([e, &exit_code] { exit_code = RunExpand(*e); });

  auto r = std::make_shared<RunOptions>();
  CLI::App* run = sweep->add_subcommand("run", "Run every trial of a spec on this machine and write the trial CSV");
  r->path.Add(*run);
  r->spec.Add(*run);
  run->add_option("--out", r->out, "Trial table to write (CSV)")->required();
  run->add_option("--threads", r->threads, "Worker threads (default: the machine's cores)");
  run->add_option("--sample", r->sample, "Run only N trials spread evenly over the sweep");
  run->add_flag("--quiet", r->quiet, "No progress line");
  run->final_callback([r, &exit_code] { exit_code = RunSweep(*r); });
}

}  // namespace vigil::cli
