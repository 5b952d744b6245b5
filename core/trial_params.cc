#include "core/trial_params.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unordered_map>

#include "core/role_policy.h"
#include "core/search_algorithm.h"
#include "core/patrol_strategy.h"

namespace vigil {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

Status Bad(const std::string& field, const std::string& rule) {
  return Status::InvalidArgument(field + ": " + rule);
}

}  // namespace

const std::vector<ParamRule>& TrialParamRules() {
  static const std::vector<ParamRule> rules = {
      {"k", "n",
       [](const TrialParams& p) {
         return p.k > p.n ? Bad("k", std::to_string(p.k) + " exceeds n = " + std::to_string(p.n)) : Status::Ok();
       }},
      {"sensing_floor", "found_threshold",
       [](const TrialParams& p) {
         return p.found_threshold < p.sensing_floor
                    ? Bad("found_threshold", "must not be below sensing_floor (" + Num(p.sensing_floor) + ")")
                    : Status::Ok();
       }},
      {"onset_min", "onset_max",
       [](const TrialParams& p) {
         return p.onset_max < p.onset_min
                    ? Bad("onset_max", "must be >= onset_min (" + std::to_string(p.onset_min) + ")")
                    : Status::Ok();
       }},
      {"onset_max", "steps",  // strictly below
       [](const TrialParams& p) {
         return p.onset_max >= p.steps ? Bad("onset_max", std::to_string(p.onset_max) +
                                                              " must be before the last step (" +
                                                              std::to_string(p.steps) + ")")
                                       : Status::Ok();
       }},
      {"idleness_from", "steps",
       [](const TrialParams& p) {
         return p.idleness_from > p.steps
                    ? Bad("idleness_from", "must be between 0 and steps (" + std::to_string(p.steps) + ")")
                    : Status::Ok();
       }},
  };
  return rules;
}

Status TrialParams::Validate() const {
  if (Status s = ValidateEach(); !s.ok()) return s;
  for (const ParamRule& r : TrialParamRules()) {
    if (Status s = r.check(*this); !s.ok()) return s;
  }
  return Status::Ok();
}

Status TrialParams::ValidateEach() const {
  auto bad = Bad;
  if (n < 1 || n > 1000) return bad("n", "must be between 1 and 1000, got " + std::to_string(n));
  if (k < 0) return bad("k", "must be >= 0, got " + std::to_string(k));
  if (!FindSearchAlgorithm(algorithm)) {
    return bad("algorithm", "unknown '" + algorithm + "' (known: " + SearchAlgorithmNames() + ")");
  }
  if (!FindPatrolStrategy(patrol)) {
    return bad("patrol", "unknown '" + patrol + "' (known: " + PatrolStrategyNames() + ")");
  }
  if (!(comm_range > 0)) return bad("comm_range", "must be > 0 metres or 'global', got " + Num(comm_range));
  if (steps < 1 || steps > 10'000'000) return bad("steps", "must be between 1 and 10000000");
  struct Positive {
    const char* name;
    double v;
  };
  for (auto [name, v] : {Positive{"g1", g1}, Positive{"g2", g2}, Positive{"edge_min", edge_min},
                         Positive{"speed", speed}, Positive{"frequency", frequency},
                         Positive{"visit_radius", visit_radius}, Positive{"ecoli_step", ecoli_step},
                         Positive{"max_velocity", max_velocity},
                         Positive{"repulsion_radius", repulsion_radius}}) {
    if (!(v > 0) || !std::isfinite(v)) return bad(name, "must be a finite number > 0, got " + Num(v));
  }
  if (g1 >= 1) return bad("g1", "must be < 1 (SEBS's lowest probability), got " + Num(g1));
  for (auto [name, v] : {Positive{"c1", c1}, Positive{"c2", c2}, Positive{"inertia", inertia},
                         Positive{"repulsion_strength", repulsion_strength},
                         Positive{"pso_min_attraction", pso_min_attraction},
                         Positive{"wall_loss", wall_loss}}) {
    if (!(v >= 0) || !std::isfinite(v)) return bad(name, "must be a finite number >= 0, got " + Num(v));
  }
  for (auto [name, v] : {Positive{"tx_power", tx_power}, Positive{"sensing_floor", sensing_floor},
                         Positive{"found_threshold", found_threshold},
                         Positive{"repulsion_cutoff", repulsion_cutoff}}) {
    if (!std::isfinite(v)) return bad(name, "must be a finite number, got " + Num(v));
  }
  for (auto [name, v] : {Positive{"hcr_distance_weight", hcr_distance_weight},
                         Positive{"hpcc_distance_weight", hpcc_distance_weight}}) {
    if (!(v >= 0) || !std::isfinite(v)) return bad(name, "must be a finite number >= 0, got " + Num(v));
  }
  if (pso_period < 1) return bad("pso_period", "must be >= 1 step");
  if (stand_still != "alone" && stand_still != "outweighs" && stand_still != "never") {
    return bad("stand_still", "must be alone, outweighs or never, got '" + stand_still + "'");
  }
  if (ecoli_first_heading != "estimate" && ecoli_first_heading != "random") {
    return bad("ecoli_first_heading", "must be estimate or random, got '" + ecoli_first_heading + "'");
  }
  if (return_target != "straight" && return_target != "path") {
    return bad("return_target", "must be straight or path, got '" + return_target + "'");
  }
  if (!(interference_distance >= 0 && interference_distance <= 1000)) {
    return bad("interference_distance",
               "must be a number of metres in [0, 1000] (0: not measured), got " + Num(interference_distance));
  }
  if (ecoli_period < 1) return bad("ecoli_period", "must be >= 1 step");
  if (!FindRolePolicy(roles)) return bad("roles", "unknown '" + roles + "' (known: " + RolePolicyNames() + ")");
  if (give_up_after < 1) return bad("give_up_after", "must be >= 1 step, got " + std::to_string(give_up_after));
  if (recruit_cap < 0) return bad("recruit_cap", "must be >= 0 robots, got " + std::to_string(recruit_cap));
  if (role_period < 1) return bad("role_period", "must be >= 1 step, got " + std::to_string(role_period));
  for (auto [name, v] : {Positive{"recruit_rssi", recruit_rssi}, Positive{"stimulus_rssi_from", stimulus_rssi_from}}) {
    if (!std::isfinite(v)) return bad(name, "must be a finite number of dBm, got " + Num(v));
  }
  for (auto [name, v] : {Positive{"threshold_signal", threshold_signal},
                         Positive{"threshold_idleness", threshold_idleness}}) {
    if (!(v > 0) || !std::isfinite(v)) return bad(name, "must be a finite number > 0, got " + Num(v));
  }
  if (!(stimulus_idleness_from >= 0) || !std::isfinite(stimulus_idleness_from)) {
    return bad("stimulus_idleness_from", "must be a finite number of steps >= 0, got " + Num(stimulus_idleness_from));
  }
  if (!(threshold_learning >= 0 && threshold_learning < 1)) {
    return bad("threshold_learning", "must be in [0, 1), got " + Num(threshold_learning));
  }
  if (onset_min < 0) return bad("onset_min", "must be >= 0");
  if (idleness_from < 0) {
    return bad("idleness_from", "must be between 0 and steps (" + std::to_string(steps) + ")");
  }
  return Status::Ok();
}

}  // namespace vigil

namespace vigil {
namespace {

enum class Kind { kInt, kDouble, kBool, kString, kSeed, kRange };

struct Field {
  ParamInfo info;
  Kind kind;
  void* (*member)(TrialParams&);
};

template <auto M>
void* MemberOf(TrialParams& p) {
  return &(p.*M);
}

#define VIGIL_FIELD(name, kind, help) \
  Field { {#name, help}, kind, &MemberOf<&TrialParams::name> }

const std::vector<Field>& Fields() {
  static const std::vector<Field> fields = {
      VIGIL_FIELD(map, Kind::kString, "map name, a file stem on the map path"),
      VIGIL_FIELD(source, Kind::kString, "source name of the map, or X,Y in metres (default: the map's first)"),
      VIGIL_FIELD(n, Kind::kInt, "team size N"),
      VIGIL_FIELD(k, Kind::kInt, "searchers among the N"),
      VIGIL_FIELD(algorithm, Kind::kString, "search algorithm: pso, ecoli, hcpso"),
      VIGIL_FIELD(comm_range, Kind::kRange, "communication range in metres, or 'global'"),
      VIGIL_FIELD(pm, Kind::kBool, "patrollers can measure the signal: true or false"),
      VIGIL_FIELD(seed, Kind::kSeed, "the trial's seed (unsigned 64-bit)"),
      VIGIL_FIELD(steps, Kind::kInt, "trial length in 1 s steps"),
      VIGIL_FIELD(patrol, Kind::kString, "patrol strategy: sebs"),
      VIGIL_FIELD(g1, Kind::kDouble, "SEBS G1"),
      VIGIL_FIELD(g2, Kind::kDouble, "SEBS G2"),
      VIGIL_FIELD(edge_min, Kind::kDouble, "SEBS minimum edge cost (graph pixels)"),
      VIGIL_FIELD(sebs_global, Kind::kBool, "SEBS arrival/intention messages reach every robot (false: comm range)"),
      VIGIL_FIELD(c1, Kind::kDouble, "PSO cognitive coefficient"),
      VIGIL_FIELD(c2, Kind::kDouble, "PSO social coefficient"),
      VIGIL_FIELD(inertia, Kind::kDouble, "PSO inertia weight"),
      VIGIL_FIELD(repulsion_strength, Kind::kDouble, "PSO repulsion at zero distance, m per update"),
      VIGIL_FIELD(repulsion_radius, Kind::kDouble, "PSO repulsion radius, m"),
      VIGIL_FIELD(repulsion_cutoff, Kind::kDouble, "PSO repulsion stops once a robot has sensed this, dBm"),
      VIGIL_FIELD(max_velocity, Kind::kDouble, "PSO maximum step per update, m"),
      VIGIL_FIELD(pso_min_attraction, Kind::kDouble, "PSO: a pull weaker than this (m per update) counts as none"),
      VIGIL_FIELD(pso_period, Kind::kInt, "steps between PSO (and HC-PSO) goal updates"),
      VIGIL_FIELD(ecoli_step, Kind::kDouble, "ECOLI run length per update, m"),
      VIGIL_FIELD(ecoli_period, Kind::kInt, "steps between ECOLI updates"),
      VIGIL_FIELD(sensing_floor, Kind::kDouble, "receiver sensitivity, dBm"),
      VIGIL_FIELD(found_threshold, Kind::kDouble, "RSSI that counts as found, dBm"),
      VIGIL_FIELD(visit_radius, Kind::kDouble, "a node is visited within this distance, m"),
      VIGIL_FIELD(onset_min, Kind::kInt, "earliest anomaly onset step"),
      VIGIL_FIELD(onset_max, Kind::kInt, "latest anomaly onset step"),
      VIGIL_FIELD(idleness_from, Kind::kInt, "first step of the idleness average"),
      VIGIL_FIELD(speed, Kind::kDouble, "robot speed, m per step"),
      VIGIL_FIELD(tx_power, Kind::kDouble, "transmitter power, dBm"),
      VIGIL_FIELD(frequency, Kind::kDouble, "transmitter frequency, Hz"),
      VIGIL_FIELD(wall_loss, Kind::kDouble, "loss per occupied cell crossed, dB"),
      // Added after the sweep seed scheme was fixed: at their defaults they
      // do not enter a trial's seed (see TrialSeed, core/sweep_spec.cc).
      VIGIL_FIELD(stand_still, Kind::kString, "PSO stands still instead of following repulsion: alone, outweighs, never"),
      VIGIL_FIELD(ecoli_first_heading, Kind::kString, "ECOLI's first heading: estimate or random"),
      VIGIL_FIELD(return_target, Kind::kString, "node a searcher returns to: straight (nearest by distance) or path"),
      VIGIL_FIELD(hcr_distance_weight, Kind::kDouble, "HCR: weight of the nearness term against idleness (1: patrolling_sim)"),
      VIGIL_FIELD(hpcc_distance_weight, Kind::kDouble, "HPCC: weight of distance against idleness, goal and way (1: patrolling_sim)"),
      VIGIL_FIELD(interference_distance, Kind::kDouble, "robots this close interfere (the interference column), m; 0: not measured"),
      VIGIL_FIELD(roles, Kind::kString, "role policy (k is the initial split): static, give-up, recruit, threshold, threshold-learn"),
      VIGIL_FIELD(give_up_after, Kind::kInt, "give-up: steps without a better estimate before a searcher patrols again"),
      VIGIL_FIELD(recruit_rssi, Kind::kDouble, "recruit: a patroller knowing an estimate this strong searches, dBm"),
      VIGIL_FIELD(recruit_cap, Kind::kInt, "recruit: only while it hears fewer searching robots than this"),
      VIGIL_FIELD(threshold_signal, Kind::kDouble, "threshold: response threshold of search, dB of stimulus"),
      VIGIL_FIELD(threshold_idleness, Kind::kDouble, "threshold: response threshold of patrol, steps of stimulus"),
      VIGIL_FIELD(stimulus_rssi_from, Kind::kDouble, "threshold: the search stimulus is the estimate's dB above this, dBm"),
      VIGIL_FIELD(stimulus_idleness_from, Kind::kDouble, "threshold: the patrol stimulus is believed idleness above this, steps"),
      VIGIL_FIELD(threshold_learning, Kind::kDouble, "threshold-learn: fraction a threshold moves per decision, in [0, 1)"),
      VIGIL_FIELD(role_period, Kind::kInt, "threshold: steps between role decisions"),
  };
  return fields;
}

#undef VIGIL_FIELD

// By name through a hash table: vigild formats and checks every trial it
// hands out and every result it stores (each a pass over all the fields),
// tens of thousands a second, where a scan of the list per field cost more
// than the formatting.
const Field* FindField(std::string_view name) {
  static const std::unordered_map<std::string_view, const Field*> by_name = [] {
    std::unordered_map<std::string_view, const Field*> m;
    for (const Field& f : Fields()) m.emplace(f.info.name, &f);
    return m;
  }();
  const auto it = by_name.find(name);
  return it == by_name.end() ? nullptr : it->second;
}

// Parses all of `s`; `out` is untouched unless it succeeds.
template <typename T>
bool ParseWhole(std::string_view s, T& out) {
  if (s.empty()) return false;
  T v{};
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return false;
  out = v;
  return true;
}

std::string FormatDouble(double v) {
  // A sweep's trials share a few values per parameter, and vigild formats
  // them for every trial it hands out or checks: remember the text of the
  // values seen last (by their bits, so the text is exactly what the
  // formatting below gives).
  thread_local std::unordered_map<std::uint64_t, std::string> seen;
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  if (auto it = seen.find(bits); it != seen.end()) return it->second;
  if (seen.size() >= 4096) seen.clear();
  // The shortest of %.15g / %.17g that reads back exactly.
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  double back = 0;
  if (!ParseWhole(std::string_view(buf), back) || back != v) std::snprintf(buf, sizeof buf, "%.17g", v);
  return seen.emplace(bits, buf).first->second;
}

}  // namespace

bool IsLateTrialParam(std::string_view name) {
  return name == "stand_still" || name == "ecoli_first_heading" || name == "return_target" ||
         name == "hcr_distance_weight" || name == "hpcc_distance_weight" ||
         name == "interference_distance" || name == "roles" || name == "give_up_after" ||
         name == "recruit_rssi" || name == "recruit_cap" || name == "threshold_signal" ||
         name == "threshold_idleness" || name == "stimulus_rssi_from" || name == "stimulus_idleness_from" ||
         name == "threshold_learning" || name == "role_period";
}

const std::vector<ParamInfo>& TrialParamInfo() {
  static const std::vector<ParamInfo> infos = [] {
    std::vector<ParamInfo> v;
    for (const Field& f : Fields()) v.push_back(f.info);
    return v;
  }();
  return infos;
}

Status SetTrialParam(TrialParams& p, std::string_view name, std::string_view value) {
  const Field* f = FindField(name);
  if (!f) return Status::InvalidArgument(std::string(name) + ": unknown parameter");
  void* m = f->member(p);
  auto bad = [&](const char* expected) {
    return Status::InvalidArgument(std::string(name) + ": '" + std::string(value.substr(0, 40)) +
                                   "' is not " + expected);
  };
  switch (f->kind) {
    case Kind::kInt:
      if (!ParseWhole(value, *static_cast<int*>(m))) return bad("an integer");
      break;
    case Kind::kSeed:
      if (!ParseWhole(value, *static_cast<std::uint64_t*>(m))) return bad("an unsigned 64-bit integer");
      break;
    case Kind::kDouble: {
      double v;
      if (!ParseWhole(value, v) || !std::isfinite(v)) return bad("a finite number");
      *static_cast<double*>(m) = v;
      break;
    }
    case Kind::kRange: {
      if (value == "global") {
        *static_cast<double*>(m) = TrialParams::kGlobal;
        break;
      }
      double v;
      if (!ParseWhole(value, v) || !std::isfinite(v)) return bad("a number of metres or 'global'");
      *static_cast<double*>(m) = v;
      break;
    }
    case Kind::kBool:
      if (value == "true") {
        *static_cast<bool*>(m) = true;
      } else if (value == "false") {
        *static_cast<bool*>(m) = false;
      } else {
        return bad("true or false");
      }
      break;
    case Kind::kString:
      *static_cast<std::string*>(m) = std::string(value);
      break;
  }
  return Status::Ok();
}

std::string FormatTrialParam(const TrialParams& p, std::string_view name) {
  const Field* f = FindField(name);
  if (!f) return "";
  void* m = f->member(const_cast<TrialParams&>(p));
  switch (f->kind) {
    case Kind::kInt:
      return std::to_string(*static_cast<int*>(m));
    case Kind::kSeed:
      return std::to_string(*static_cast<std::uint64_t*>(m));
    case Kind::kDouble:
      return FormatDouble(*static_cast<double*>(m));
    case Kind::kRange: {
      const double v = *static_cast<double*>(m);
      return v == TrialParams::kGlobal ? "global" : FormatDouble(v);
    }
    case Kind::kBool:
      return *static_cast<bool*>(m) ? "true" : "false";
    case Kind::kString:
      return *static_cast<std::string*>(m);
  }
  return "";
}

}  // namespace vigil
