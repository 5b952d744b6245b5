// `vigil sim`: one trial, no server. Parameters come from a JSON file
// (--config, keys = parameter names) and/or flags (one per parameter, flags
// win); the outcome is printed as one JSON object.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "client/cli_common.h"
#include "client/telemetry_writer.h"
#include "core/params_json.h"
#include "core/trial.h"

namespace vigil::cli {
namespace {

struct SimOptions {
  MapPathOptions path;
  std::string config;
  std::string telemetry;
  std::map<std::string, std::string> flags;  // parameter name -> text, set flags only
};

std::string FlagName(const std::string& param) {
  std::string f = param;
  for (char& c : f) {
    if (c == '_') c = '-';
  }
  return f;
}

Status ApplyConfig(const std::string& file, TrialParams& p) {
  std::ifstream in(file);
  if (!in) return Status::NotFound("--config " + file + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ApplyParamsJson(ss.str(), p, file);
}

nlohmann::json ResultJson(const TrialParams& p, const TrialResult& r, const SignalSource& src) {
  nlohmann::json j;
  nlohmann::json params;
  for (const ParamInfo& info : TrialParamInfo()) params[info.name] = FormatTrialParam(p, info.name);
  params["source"] = src.name;
  j["params"] = params;
  j["idleness"] = r.idleness;
  j["max_idleness"] = r.max_idleness;
  j["ttf"] = r.ttf;
  j["found"] = r.found;
  j["onset"] = r.onset;
  j["found_step"] = r.found ? nlohmann::json(r.found_step) : nlohmann::json(nullptr);
  j["found_by"] = r.found ? nlohmann::json(r.found_by) : nlohmann::json(nullptr);
  j["search_steps"] = r.search_steps;
  j["visit_idleness"] = r.visit_idleness;
  j["visit_idleness_worst"] = r.visit_idleness_worst;
  j["visit_idleness_sd"] = r.visit_idleness_sd;
  j["visit_idleness_max"] = r.visit_idleness_max;
  // null when interference_distance is 0 (not measured).
  j["interference"] = r.interference < 0 ? nlohmann::json(nullptr) : nlohmann::json(r.interference);
  j["searchers"] = r.searchers;
  // The role policy's changes (0 under static), per robot too, and each
  // robot's steps in search mode.
  j["role_switches"] = r.role_switches;
  j["robot_role_switches"] = r.robot_role_switches;
  j["robot_search_steps"] = r.robot_search_steps;
  j["node_idleness"] = r.node_idleness;
  return j;
}

int RunSim(const SimOptions& o) {
  TrialParams p;
  if (!o.config.empty()) {
    if (Status s = ApplyConfig(o.config, p); !s.ok()) return Fail(s);
  }
  for (const auto& [name, text] : o.flags) {
    if (Status s = SetTrialParam(p, name, text); !s.ok()) {
      // Name the flag as it was typed: "--comm-range: ..." rather than the field.
      return Fail(Status::InvalidArgument("--" + FlagName(name) + s.message().substr(name.size())));
    }
  }
  if (Status s = p.Validate(); !s.ok()) return Fail(s);
  auto bundle = o.path.Catalog().Load(p.map);
  if (!bundle.ok()) return Fail(bundle.status());
  auto source = ResolveSource(*bundle.value(), p.source);
  if (!source.ok()) return Fail(source.status());
  auto world = TrialWorld::Make(bundle.value(), source.value(), p);
  if (!world.ok()) return Fail(world.status());

  std::unique_ptr<TelemetryFileWriter> writer;
  if (!o.telemetry.empty()) {
    auto w = TelemetryFileWriter::Open(o.telemetry);
    if (!w.ok()) return Fail(w.status());
    writer = std::move(w).value();
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto result = RunTrial(*world.value(), p, writer.get());
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!result.ok()) return Fail(result.status());
  if (writer) {
    if (Status s = writer->Close(); !s.ok()) return Fail(s);
  }
  nlohmann::json j = ResultJson(p, result.value(), source.value());
  j["wall_ms"] = ms;
  // JSON escapes the control characters of names; bytes that are not UTF-8
  // become U+FFFD.
  std::printf("%s\n", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
  return kExitOk;
}

}  // namespace

void RegisterSimCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<SimOptions>();
  CLI::App* cmd = app.add_subcommand("sim", "Run one trial locally and print its outcome as JSON");
  o->path.Add(*cmd);
  cmd->add_option("--config", o->config, "JSON file of parameters (keys as the flags, with '_')");
  cmd->add_option("--telemetry", o->telemetry, "Write every step to FILE (.csv: CSV, else NDJSON)");
  const TrialParams defaults;
  for (const ParamInfo& info : TrialParamInfo()) {
    const std::string name = info.name;
    cmd->add_option_function<std::string>(
           "--" + FlagName(name), [o, name](const std::string& v) { o->flags[name] = v; },
           std::string(info.help) + " [default: " +
               (name == "source" ? std::string("first of the map") : FormatTrialParam(defaults, name)) + "]")
        ->type_name(name == "pm" || name == "sebs_global" ? "true|false" : "");
  }
  cmd->final_callback([o, &exit_code] { exit_code = RunSim(*o); });
}

}  // namespace vigil::cli
