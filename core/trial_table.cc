#include "core/trial_table.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <map>
#include <set>
#include <utility>

#include "core/role_policy.h"

namespace vigil {
namespace {

constexpr std::array<const char*, 12> kAnalysisColumns = {
    "map", "n", "k", "algorithm", "comm_range", "pm", "source", "repeat", "seed", "idleness", "ttf", "found"};
constexpr std::array<const char*, 6> kOutcomeColumns = {"index",     "onset",        "found_step",
                                                        "found_by",  "max_idleness", "search_steps"};
// After map_sha256, so that every earlier column keeps its position.
constexpr std::array<const char*, 5> kPatrolMetricColumns = {"visit_idleness", "visit_idleness_worst",
                                                             "visit_idleness_sd", "visit_idleness_max", "interference"};
// After the patrol metrics: the role policy and its parameters (late
// parameters, so not among the parameter columns), then the role outcomes.
constexpr std::array<const char*, 10> kRoleParamColumns = {
    "roles",              "give_up_after",      "recruit_rssi",           "recruit_cap",        "threshold_signal",
    "threshold_idleness", "stimulus_rssi_from", "stimulus_idleness_from", "threshold_learning", "role_period"};
constexpr std::array<const char*, 3> kRoleOutcomeColumns = {"role_switches", "robot_role_switches",
                                                            "robot_search_steps"};

bool IsAnalysisColumn(std::string_view name) {
  for (const char* c : kAnalysisColumns) {
    if (name == c) return true;
  }
  return false;
}

std::string Real(double v) {
  // std::to_chars with a precision writes exactly what printf's "%.10g"
  // writes (the standard defines it so), several times faster: a result
  // has one of these per patrol node, and vigild writes them again to check
  // every result it is sent.
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 10);
  if (ec != std::errc()) {
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
  }
  return std::string(buf, end);
}

// One CSV record; quotes as RFC 4180 (a field may be quoted, "" is a quote).
// Returns false on an unterminated quote. `pos` moves past the line.
bool NextRecord(std::string_view text, std::size_t& pos, std::vector<std::string>& fields, int& line) {
  fields.clear();
  std::string field;
  bool quoted = false, any = false;
  while (pos < text.size()) {
    const char c = text[pos++];
    any = true;
    if (quoted) {
      if (c == '"') {
        if (pos < text.size() && text[pos] == '"') {
          field += '"';
          ++pos;
        } else {
          quoted = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(std::move(field));
      field.clear();
    } else if (c == '\n') {
      fields.push_back(std::move(field));
      return true;
    } else if (c != '\r') {
      field += c;
    }
  }
  if (quoted) return false;
  if (any) fields.push_back(std::move(field));
  return true;
}

template <typename T>
bool ParseNumber(const std::string& s, T& out) {
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

bool ParseBool(const std::string& s, bool& out) {
  if (s == "true" || s == "True" || s == "TRUE" || s == "1") {
    out = true;
  } else if (s == "false" || s == "False" || s == "FALSE" || s == "0") {
    out = false;
  } else {
    return false;
  }
  return true;
}

// A whole number, also as pandas may write it ("107.0").
bool ParseWhole(const std::string& s, long long& out) {
  if (ParseNumber(s, out)) return true;
  double d;
  if (!ParseNumber(s, d) || !std::isfinite(d) || d != std::floor(d) || std::abs(d) > 9e15) return false;
  out = static_cast<long long>(d);
  return true;
}

// "3;0;12": a per-robot field.
std::string JoinInts(const std::vector<int>& v) {
  std::string out;
  for (int x : v) {
    if (!out.empty()) out += ';';
    out += std::to_string(x);
  }
  return out;
}

// A per-robot check: `v` holds one value per robot, each in 0..most,
// summing to `total`.
std::optional<std::string> PerRobotFault(const std::vector<int>& v, int n, std::int64_t most, std::int64_t total,
                                         const char* total_name) {
  if (v.size() != static_cast<std::size_t>(std::max(n, 0))) {
    return "holds " + std::to_string(v.size()) + " values, the trial has n = " + std::to_string(n) + " robots";
  }
  std::int64_t sum = 0;
  for (int x : v) {
    if (x < 0 || x > most) return "holds a value that is not in 0.." + std::to_string(most);
    sum += x;
  }
  if (sum != total) {
    return std::string("sums to ") + std::to_string(sum) + ", not " + total_name + " = " + std::to_string(total);
  }
  return std::nullopt;
}

}  // namespace

std::vector<std::string> SplitCsvRecord(std::string_view line) {
  std::vector<std::string> fields;
  std::size_t pos = 0;
  int lines = 1;
  NextRecord(line, pos, fields, lines);
  return fields;
}

TrialRow MakeTrialRow(const TrialParams& p, int repeat, const TrialResult& r) {
  TrialRow row;
  row.map = p.map;
  row.n = p.n;
  row.k = p.k;
  row.algorithm = p.algorithm;
  row.comm_range = FormatTrialParam(p, "comm_range");
  row.pm = p.pm;
  row.source = p.source;
  row.repeat = repeat;
  row.seed = p.seed;
  row.idleness = r.idleness;
  row.ttf = r.ttf;
  row.found = r.found;
  row.roles = p.roles;
  row.role_config = RoleConfigOf(p);
  row.role_switches = r.role_switches;
  return row;
}

std::string TrialCsvHeader() {
  std::string h;
  for (const char* c : kAnalysisColumns) h += std::string(h.empty() ? "" : ",") + c;
  for (const char* c : kOutcomeColumns) h += std::string(",") + c;
  for (const ParamInfo& info : TrialParamInfo()) {
    if (!IsAnalysisColumn(info.name) && !IsLateTrialParam(info.name)) h += std::string(",") + info.name;
  }
  h += ",node_idleness,map_sha256";
  for (const char* c : kPatrolMetricColumns) h += std::string(",") + c;
  for (const char* c : kRoleParamColumns) h += std::string(",") + c;
  for (const char* c : kRoleOutcomeColumns) h += std::string(",") + c;
  return h + "\n";
}

std::string TrialCsvLine(std::uint64_t index, const TrialParams& p, int repeat, const TrialResult& r,
                         const std::string& map_sha256) {
  std::string s;
  s.reserve(512);
  auto add = [&](const std::string& v) {
    if (!s.empty()) s += ',';
    if (v.find_first_of(",\"\r\n") == std::string::npos) {
      s += v;
      return;
    }
    s += '"';  // RFC 4180: a source given as "X,Y" must stay one field
    for (char c : v) {
      if (c == '"') s += '"';
      s += c;
    }
    s += '"';
  };
  add(p.map);
  add(std::to_string(p.n));
  add(std::to_string(p.k));
  add(p.algorithm);
  add(FormatTrialParam(p, "comm_range"));
  add(p.pm ? "true" : "false");
  add(p.source);
  add(std::to_string(repeat));
  add(std::to_string(p.seed));
  add(Real(r.idleness));
  add(std::to_string(r.ttf));
  add(r.found ? "true" : "false");
  add(std::to_string(index));
  add(std::to_string(r.onset));
  add(r.found ? std::to_string(r.found_step) : "");
  add(r.found_by);
  add(Real(r.max_idleness));
  add(std::to_string(r.search_steps));
  for (const ParamInfo& info : TrialParamInfo()) {
    if (!IsAnalysisColumn(info.name) && !IsLateTrialParam(info.name)) add(FormatTrialParam(p, info.name));
  }
  std::string nodes;
  for (double v : r.node_idleness) {
    if (!nodes.empty()) nodes += ';';
    nodes += Real(v);
  }
  add(nodes);
  add(map_sha256);
  add(Real(r.visit_idleness));
  add(Real(r.visit_idleness_worst));
  add(Real(r.visit_idleness_sd));
  add(Real(r.visit_idleness_max));
  // Empty when the trial measures none (interference_distance 0), whatever
  // the value says.
  add(p.interference_distance > 0 ? std::to_string(r.interference) : std::string());
  for (const char* c : kRoleParamColumns) add(FormatTrialParam(p, c));
  add(std::to_string(r.role_switches));
  add(JoinInts(r.robot_role_switches));
  add(JoinInts(r.robot_search_steps));
  return s + "\n";
}

std::string TrialCsvReal(double v) { return Real(v); }

std::optional<OutcomeFault> FindOutcomeFault(const TrialResult& r, const TrialParams& p, int nodes) {
  auto fault = [](std::string field, std::string why) { return OutcomeFault{std::move(field), std::move(why)}; };
  const std::string steps = std::to_string(p.steps);
  // No node waits longer than the trial lasts.
  if (!std::isfinite(r.idleness) || r.idleness < 0 || r.idleness > p.steps) {
    return fault("idleness", "is not a number in 0.." + steps + " (the trial's steps)");
  }
  if (!std::isfinite(r.max_idleness) || r.max_idleness < r.idleness || r.max_idleness > p.steps) {
    return fault("max_idleness", "is not a number in idleness.." + steps + " (the trial's steps)");
  }
  const int onset_max = std::min(p.onset_max, p.steps);
  if (r.onset < p.onset_min || r.onset > onset_max) {
    return fault("onset", "is not a step in " + std::to_string(p.onset_min) + ".." + std::to_string(onset_max) +
                              " (the trial's onset window)");
  }
  if (r.ttf < 0 || r.ttf > p.steps - r.onset) {
    return fault("ttf", "is not a number of steps in 0.." + std::to_string(p.steps - r.onset));
  }
  if (r.found) {
    if (r.found_step < r.onset || r.found_step > p.steps) return fault("found_step", "is not a step in onset..steps");
    if (r.found_by != "searcher" && r.found_by != "patroller") {
      return fault("found_by", "is not searcher or patroller");
    }
  } else {
    if (r.found_step != -1) return fault("found_step", "is not -1 (the source was not found)");
    if (!r.found_by.empty()) return fault("found_by", "is not empty (the source was not found)");
  }
  // TTF is found_step - onset, or steps - onset when not found (censored).
  if (r.ttf != (r.found ? r.found_step : p.steps) - r.onset) {
    return fault("ttf", r.found ? "is not found_step - onset" : "is not steps - onset (the source was not found)");
  }
  // Robot-steps in search mode: at most every robot at every step.
  const std::int64_t robot_steps = static_cast<std::int64_t>(std::max(p.n, 0)) * std::max(p.steps, 0);
  if (r.search_steps < 0 || r.search_steps > robot_steps) {
    return fault("search_steps", "is not a whole number in 0.." + std::to_string(robot_steps) + " (n × steps)");
  }
  // patrolling_sim's metrics: idleness at visits lies within the trial,
  // node means between their mean and the largest single one, and a robot
  // interferes at most once per step.
  for (auto [name, v] : {std::pair{"visit_idleness", r.visit_idleness},
                         std::pair{"visit_idleness_worst", r.visit_idleness_worst},
                         std::pair{"visit_idleness_sd", r.visit_idleness_sd},
                         std::pair{"visit_idleness_max", r.visit_idleness_max}}) {
    if (!std::isfinite(v) || v < 0 || v > p.steps) {
      return fault(name, "is not a number in 0.." + steps + " (the trial's steps)");
    }
  }
  if (r.visit_idleness_worst < r.visit_idleness) return fault("visit_idleness_worst", "is below visit_idleness");
  if (r.visit_idleness_max < r.visit_idleness_worst) {
    return fault("visit_idleness_max", "is below visit_idleness_worst");
  }
  if (r.visit_idleness_max != std::floor(r.visit_idleness_max)) {
    return fault("visit_idleness_max", "is not a whole number of steps");
  }
  // With interference_distance 0 nothing is measured and the value is not
  // stored (TrialCsvLine leaves the field empty).
  if (p.interference_distance > 0 && (r.interference < 0 || r.interference > robot_steps)) {
    return fault("interference", "is not a whole number in 0.." + std::to_string(robot_steps) + " (n × steps)");
  }
  // Roles: a robot changes role at most once a step; under static never.
  if (r.role_switches < 0 || r.role_switches > robot_steps) {
    return fault("role_switches", "is not a whole number in 0.." + std::to_string(robot_steps) + " (n × steps)");
  }
  if (p.roles == "static" && r.role_switches != 0) {
    return fault("role_switches", "is not 0 (roles = static: no robot changes role)");
  }
  if (auto why = PerRobotFault(r.robot_role_switches, p.n, std::max(p.steps, 0), r.role_switches, "role_switches")) {
    return fault("robot_role_switches", *why);
  }
  if (auto why = PerRobotFault(r.robot_search_steps, p.n, std::max(p.steps, 0), r.search_steps, "search_steps")) {
    return fault("robot_search_steps", *why);
  }
  const std::size_t count = r.node_idleness.size();
  if (nodes >= 0 && count != static_cast<std::size_t>(nodes)) {
    return fault("node_idleness", "holds " + std::to_string(count) + " values, the map has " +
                                      std::to_string(nodes) + " nodes");
  }
  if (count > static_cast<std::size_t>(kMaxTrialNodes)) {
    return fault("node_idleness", "holds " + std::to_string(count) + " values, more than " +
                                      std::to_string(kMaxTrialNodes) + " (no map has so many nodes)");
  }
  for (double v : r.node_idleness) {
    if (!std::isfinite(v) || v < 0 || v > p.steps) {
      return fault("node_idleness", "holds a value that is not in 0.." + steps + " (the trial's steps)");
    }
  }
  return std::nullopt;
}

Result<std::vector<TrialRow>> ParseTrialCsv(std::string_view text, const std::string& source) {
  std::size_t pos = 0;
  int line = 1;
  std::vector<std::string> fields;
  // Skip '#' comment lines before the header.
  while (pos < text.size() && text[pos] == '#') {
    while (pos < text.size() && text[pos++] != '\n') {
    }
    ++line;
  }
  const int header_line = line;
  if (!NextRecord(text, pos, fields, line) || fields.empty() || (fields.size() == 1 && fields[0].empty())) {
    return Status::InvalidArgument(source + ": empty file: expected a header row with the columns " +
                                   "map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found");
  }
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (!col.emplace(fields[i], i).second) {
      return Status::InvalidArgument(source + ":" + std::to_string(header_line) + ": column '" + fields[i] +
                                     "' appears twice in the header");
    }
  }
  std::string missing;
  for (const char* c : kAnalysisColumns) {
    if (!col.count(c)) missing += (missing.empty() ? "" : ", ") + std::string(c);
  }
  if (!missing.empty()) {
    return Status::InvalidArgument(source + ":" + std::to_string(header_line) + ": missing column(s) " + missing);
  }
  const std::size_t width = fields.size();
  const auto sha_col = col.find("map_sha256");  // optional: tables before it lack it
  // Optional too (tables before the role policies lack them): a missing or
  // empty field reads as static, its default parameters and no switch.
  auto optional = [&](const char* column) -> const std::string* {
    const auto it = col.find(column);
    return it == col.end() || fields[it->second].empty() ? nullptr : &fields[it->second];
  };
  std::vector<TrialRow> rows;
  while (pos < text.size()) {
    ++line;
    const int this_line = line;
    if (!NextRecord(text, pos, fields, line)) {
      return Status::InvalidArgument(source + ":" + std::to_string(this_line) + ": unterminated quoted field");
    }
    if (fields.size() == 1 && fields[0].empty()) continue;  // blank line
    if (fields.size() != width) {
      return Status::InvalidArgument(source + ":" + std::to_string(this_line) + ": " +
                                     std::to_string(fields.size()) + " fields, the header has " +
                                     std::to_string(width));
    }
    auto bad = [&](const char* column, const std::string& expected) {
      const std::string& v = fields[col.at(column)];
      return Status::InvalidArgument(source + ":" + std::to_string(this_line) + ": column '" + column + "': '" +
                                     v.substr(0, 40) + "' is not " + expected);
    };
    auto f = [&](const char* column) -> const std::string& { return fields[col.at(column)]; };
    TrialRow r;
    long long whole = 0;
    r.map = f("map");
    if (r.map.empty()) return bad("map", "a map name");
    if (!ParseWhole(f("n"), whole) || whole < 1 || whole > 1000) return bad("n", "a team size between 1 and 1000");
    r.n = static_cast<int>(whole);
    if (!ParseWhole(f("k"), whole) || whole < 0 || whole > r.n) {
      return bad("k", "a number of searchers between 0 and n = " + std::to_string(r.n));
    }
    r.k = static_cast<int>(whole);
    r.algorithm = f("algorithm");
    if (r.algorithm.empty()) return bad("algorithm", "an algorithm name");
    r.comm_range = f("comm_range");
    double range = 0;
    if (r.comm_range != "global" && (!ParseNumber(r.comm_range, range) || !(range > 0) || !std::isfinite(range))) {
      return bad("comm_range", "a range in metres > 0 or 'global'");
    }
    if (r.comm_range != "global") {  // one spelling per range: "4.0" and "4" group together
      TrialParams p;
      p.comm_range = range;
      r.comm_range = FormatTrialParam(p, "comm_range");
    }
    if (!ParseBool(f("pm"), r.pm)) return bad("pm", "true or false");
    r.source = f("source");
    if (!ParseWhole(f("repeat"), whole) || whole < 0) return bad("repeat", "a whole number >= 0");
    r.repeat = static_cast<int>(whole);
    if (!ParseNumber(f("seed"), r.seed)) return bad("seed", "an unsigned 64-bit integer");
    if (!ParseNumber(f("idleness"), r.idleness) || !std::isfinite(r.idleness) || r.idleness < 0) {
      return bad("idleness", "a number >= 0");
    }
    if (!ParseWhole(f("ttf"), whole) || whole < 0) return bad("ttf", "a whole number of steps >= 0");
    r.ttf = static_cast<double>(whole);
    if (!ParseBool(f("found"), r.found)) return bad("found", "true or false");
    if (sha_col != col.end()) r.map_sha256 = fields[sha_col->second];
    if (const std::string* roles = optional("roles")) {
      const RolePolicy* policy = FindRolePolicy(*roles);
      if (!policy) return bad("roles", "a role policy (" + RolePolicyNames() + ")");
      TrialParams p;
      p.roles = *roles;
      for (const char* name : policy->params()) {
        const std::string* v = optional(name);
        if (!v) continue;
        if (Status st = SetTrialParam(p, name, *v); !st.ok()) {
          return Status::InvalidArgument(source + ":" + std::to_string(this_line) + ": column '" + name +
                                         "': " + st.message());
        }
      }
      r.roles = p.roles;
      r.role_config = RoleConfigOf(p);
    }
    if (const std::string* switches = optional("role_switches")) {
      if (!ParseWhole(*switches, whole) || whole < 0 || whole > 2147483647) {
        return bad("role_switches", "a whole number >= 0");
      }
      r.role_switches = static_cast<int>(whole);
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace vigil

