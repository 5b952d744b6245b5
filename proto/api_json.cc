#include "proto/api_json.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "core/trial_table.h"

namespace vigil {
namespace {

nlohmann::json Reading(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

const char* StatusCodeName(grpc::StatusCode code) {
  static const char* const kNames[] = {
      "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
      "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
      "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
      "DATA_LOSS", "UNAUTHENTICATED"};
  const int c = static_cast<int>(code);
  return c >= 0 && c <= 16 ? kNames[c] : "UNKNOWN";
}

const char* SweepStateName(v1::SweepState s) {
  switch (s) {
    case v1::SWEEP_STATE_QUEUED: return "queued";
    case v1::SWEEP_STATE_RUNNING: return "running";
    case v1::SWEEP_STATE_DONE: return "done";
    case v1::SWEEP_STATE_CANCELLED: return "cancelled";
    case v1::SWEEP_STATE_FAILED: return "failed";
    default: return "unknown";
  }
}

const char* TrialStateName(v1::TrialState s) {
  switch (s) {
    case v1::TRIAL_STATE_QUEUED: return "queued";
    case v1::TRIAL_STATE_LEASED: return "leased";
    case v1::TRIAL_STATE_DONE: return "done";
    case v1::TRIAL_STATE_FAILED: return "failed";
    default: return "unknown";
  }
}

nlohmann::json SweepToJson(const v1::Sweep& s) {
  return {{"id", s.id()},
          {"name", s.name()},
          {"state", SweepStateName(s.state())},
          {"total", s.total()},
          {"queued", s.queued()},
          {"leased", s.leased()},
          {"done", s.done()},
          {"failed", s.failed()},
          {"record_telemetry", s.record_telemetry()},
          {"created_unix_ms", s.created_unix_ms()},
          {"finished_unix_ms", s.finished_unix_ms()}};
}

nlohmann::json ProgressToJson(const v1::SweepProgress& p) {
  return {{"sweep", SweepToJson(p.sweep())},
          {"trials_per_second", p.trials_per_second()},
          {"eta_seconds", p.eta_seconds() >= 0 ? nlohmann::json(p.eta_seconds()) : nlohmann::json(nullptr)}};
}

nlohmann::json TrialToJson(const v1::GetTrialResponse& t) {
  nlohmann::json j = {{"state", TrialStateName(t.state())},
                      {"attempts", t.attempts()},
                      {"worker", t.worker()},
                      {"params", nlohmann::json::parse(t.params_json(), nullptr, false)}};
  if (!t.last_error().empty()) j["last_error"] = t.last_error();
  if (t.has_result()) {
    const v1::TrialResult& r = t.result();
    j["result"] = {{"idleness", r.idleness()},
                   {"ttf", r.ttf()},
                   {"found", r.found()},
                   {"csv_line", r.csv_line()},
                   {"map_sha256", r.map_sha256()}};
    // The patrol metrics, from the line by the header's column names; null
    // in a line stored before they were columns.
    static const std::vector<std::string> names = SplitCsvRecord(TrialCsvHeader());
    const std::vector<std::string> fields = SplitCsvRecord(r.csv_line());
    for (const char* c : {"visit_idleness", "visit_idleness_worst", "visit_idleness_sd", "visit_idleness_max",
                          "interference"}) {
      const std::size_t at = static_cast<std::size_t>(std::find(names.begin(), names.end(), c) - names.begin());
      const bool has = at < fields.size() && !fields[at].empty();
      j["result"][c] = has ? nlohmann::json(std::strtod(fields[at].c_str(), nullptr)) : nlohmann::json(nullptr);
    }
    // The role policy and what it did: roles "static" and the rest null in
    // a line stored before they were columns; per robot as arrays.
    auto field = [&](const char* c) -> const std::string* {
      const std::size_t at = static_cast<std::size_t>(std::find(names.begin(), names.end(), c) - names.begin());
      return at < fields.size() && !fields[at].empty() ? &fields[at] : nullptr;
    };
    const std::string* roles = field("roles");
    j["result"]["roles"] = roles ? *roles : std::string("static");
    const std::string* switches = field("role_switches");
    j["result"]["role_switches"] =
        switches ? nlohmann::json(std::strtoll(switches->c_str(), nullptr, 10)) : nlohmann::json(nullptr);
    for (const char* c : {"robot_role_switches", "robot_search_steps"}) {
      const std::string* list = field(c);
      if (!list) {
        j["result"][c] = nullptr;
        continue;
      }
      nlohmann::json values = nlohmann::json::array();
      for (std::size_t at = 0; at <= list->size();) {
        const std::size_t semi = std::min(list->find(';', at), list->size());
        values.push_back(std::strtoll(list->c_str() + at, nullptr, 10));
        at = semi + 1;
      }
      j["result"][c] = std::move(values);
    }
  }
  return j;
}

nlohmann::json FrameToJson(const v1::TelemetryFrame& f) {
  nlohmann::json robots = nlohmann::json::array();
  for (const v1::RobotTelemetry& r : f.robots()) {
    robots.push_back({{"id", r.id()},
                      {"role", r.role()},
                      {"mode", r.mode()},
                      {"x", r.x()},
                      {"y", r.y()},
                      {"goal", r.has_goal() ? nlohmann::json{r.goal_x(), r.goal_y()} : nlohmann::json(nullptr)},
                      {"rssi", Reading(r.rssi())},
                      {"best", r.has_estimate() ? nlohmann::json{r.best_x(), r.best_y()} : nlohmann::json(nullptr)},
                      {"best_rssi", Reading(r.best_rssi())},
                      {"knows_found", r.knows_found()}});
  }
  return {{"step", f.step()},
          {"signal_on", f.signal_on()},
          {"found", f.found()},
          {"last", f.last()},
          {"robots", std::move(robots)},
          {"node_idleness", nlohmann::json(std::vector<double>(f.node_idleness().begin(), f.node_idleness().end()))}};
}

nlohmann::json MapToJson(const v1::MapInfo& m) {
  if (!m.error().empty()) return {{"name", m.name()}, {"error", m.error()}};
  nlohmann::json sources = nlohmann::json::array();
  for (const v1::MapSource& s : m.sources()) {
    sources.push_back({{"name", s.name()}, {"x", s.x()}, {"y", s.y()}, {"note", s.note()}});
  }
  nlohmann::json support = nlohmann::json::array();
  for (const v1::PatrolSupport& p : m.patrol_support()) {
    nlohmann::json unsupported = nlohmann::json::array();
    for (const v1::UnsupportedTeam& u : p.unsupported()) {
      unsupported.push_back({{"team_size", u.team_size()}, {"reason", u.reason()}});
    }
    support.push_back({{"strategy", p.strategy()}, {"unsupported", std::move(unsupported)}});
  }
  return {{"name", m.name()},         {"description", m.description()}, {"width_m", m.width_m()},
          {"height_m", m.height_m()}, {"resolution", m.resolution()},   {"nodes", m.nodes()},
          {"edges", m.edges()},       {"sources", std::move(sources)}, {"sha256", m.sha256()},
          {"patrol_support", std::move(support)}};
}

nlohmann::json WorkerToJson(const v1::WorkerInfo& w) {
  return {{"id", w.id()},
          {"name", w.name()},
          {"host", w.host()},
          {"threads", w.threads()},
          {"registered_unix_ms", w.registered_unix_ms()},
          {"last_heard_unix_ms", w.last_heard_unix_ms()},
          {"connected", w.connected()},
          {"left", w.left()},
          {"leased", w.leased()},
          {"done", w.done()},
          {"trials_per_second", w.trials_per_second()},
          {"healthy", w.healthy()},
          {"recent_errors", w.recent_errors()},
          {"errors", w.errors()},
          {"last_error", w.last_error()},
          {"last_error_unix_ms", w.last_error_unix_ms()},
          {"paused_until_unix_ms", w.paused_until_unix_ms()}};
}

}  // namespace vigil
