// The adaptive-roles study. Rows are normalised once, grouped into points
// with ordered maps (so nothing depends on hash order), and every
// comparison reads the same normalised values. The bootstrap resamples
// (idleness, TTF) pairs by counting draws over each cell's sorted values,
// as the paper's step 5 does (core/analysis.cc), so a resample costs one
// pass per cell and the two medians of a resample come from the same draws.
#include "report/adaptive_study.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <thread>
#include <tuple>

#include "core/random.h"
#include "core/role_policy.h"
#include "report/svg_chart.h"

namespace vigil {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double RangeKey(const std::string& r) { return r == "global" ? INFINITY : std::strtod(r.c_str(), nullptr); }

bool Dominates(double ax, double ay, double bx, double by) {
  return ax <= bx && ay <= by && (ax < bx || ay < by);
}

double Median(std::vector<double> v) { return v.empty() ? kNaN : MedianInPlace(v); }

// Registry order after static, then any other name in name order.
std::vector<std::string> PolicyOrder(const std::set<std::string>& seen) {
  std::vector<std::string> out;
  const std::string names = RolePolicyNames();
  for (std::size_t start = 0; start < names.size();) {
    std::size_t end = names.find(", ", start);
    if (end == std::string::npos) end = names.size();
    const std::string name = names.substr(start, end - start);
    if (name != "static" && seen.count(name)) out.push_back(name);
    start = end + 2;
  }
  for (const std::string& s : seen) {
    if (s != "static" && std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  }
  return out;
}

// A cell's pairs prepared for resampling: each value's place in its
// metric's sorted order.
struct Prepared {
  std::vector<double> idle_sorted, ttf_sorted;
  std::vector<std::uint32_t> idle_rank, ttf_rank;
};

struct Tally {
  std::vector<std::uint32_t> dominance, front;
};

void ResampleRange(const std::vector<Prepared>& cells, std::size_t statics, int knee, int first, int stride,
                   int bootstrap, std::uint64_t seed, Tally& tally) {
  const std::size_t nc = cells.size();
  std::vector<double> bx(nc), by(nc);
  std::vector<std::uint32_t> ci, ct;
  for (int b = first; b < bootstrap; b += stride) {
    Rng rng(DeriveSeed(seed, static_cast<std::uint64_t>(b)));
    for (std::size_t i = 0; i < nc; ++i) {
      const Prepared& c = cells[i];
      const std::size_t m = c.idle_sorted.size();
      if (m == 0) {
        bx[i] = by[i] = kNaN;
        continue;
      }
      ci.assign(m, 0);
      ct.assign(m, 0);
      for (std::size_t q = 0; q < m; ++q) {
        const std::size_t j = rng.Below(m);
        ++ci[c.idle_rank[j]];
        ++ct[c.ttf_rank[j]];
      }
      bx[i] = MedianFromCounts(ci, c.idle_sorted);
      by[i] = MedianFromCounts(ct, c.ttf_sorted);
    }
    for (std::size_t a = statics; a < nc; ++a) {
      const std::size_t q = a - statics;
      if (knee >= 0 && Dominates(bx[a], by[a], bx[knee], by[knee])) ++tally.dominance[q];
      bool dominated = false;
      for (std::size_t s = 0; s < statics && !dominated; ++s) dominated = Dominates(bx[s], by[s], bx[a], by[a]);
      if (!dominated) ++tally.front[q];
    }
  }
}

std::string PmText(bool pm) { return pm ? "true" : "false"; }

}  // namespace

DominanceRates BootstrapDominance(std::span<const PairSample> statics, int knee,
                                  std::span<const PairSample> candidates, int bootstrap, std::uint64_t seed,
                                  int threads) {
  DominanceRates out;
  if (bootstrap <= 0) {
    out.dominance.assign(candidates.size(), kNaN);
    out.front.assign(candidates.size(), kNaN);
    return out;
  }
  std::vector<Prepared> cells;
  for (auto group : {statics, candidates}) {
    for (const PairSample& s : group) {
      Prepared p;
      RankValues(s.idleness, p.idle_sorted, p.idle_rank);
      RankValues(s.ttf, p.ttf_sorted, p.ttf_rank);
      cells.push_back(std::move(p));
    }
  }
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::clamp(threads, 1, bootstrap);
  std::vector<Tally> tallies(threads);
  for (Tally& t : tallies) {
    t.dominance.assign(candidates.size(), 0);
    t.front.assign(candidates.size(), 0);
  }
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) {
    pool.emplace_back([&, t] { ResampleRange(cells, statics.size(), knee, t, threads, bootstrap, seed, tallies[t]); });
  }
  ResampleRange(cells, statics.size(), knee, 0, threads, bootstrap, seed, tallies[0]);
  for (std::thread& th : pool) th.join();
  for (std::size_t q = 0; q < candidates.size(); ++q) {
    std::uint64_t d = 0, f = 0;
    for (const Tally& t : tallies) {
      d += t.dominance[q];
      f += t.front[q];
    }
    out.dominance.push_back(static_cast<double>(d) / bootstrap);
    out.front.push_back(static_cast<double>(f) / bootstrap);
  }
  return out;
}

bool HasAdaptiveStudy(std::span<const TrialRow> rows) {
  bool fixed = false, adaptive = false;
  for (const TrialRow& r : rows) (r.roles == "static" ? fixed : adaptive) = true;
  return fixed && adaptive;
}

namespace {

std::string AlgorithmLabel(const std::string& a) {
  return a == "hcpso" ? "HC-PSO" : a == "pso" ? "PSO" : a == "ecoli" ? "ECOLI" : a;
}

// The study's working state: the rows' normalised values, the points'
// member rows.
struct Work {
  std::span<const TrialRow> rows;
  std::vector<double> idle, ttf;            // normalised, row order
  std::vector<std::vector<std::size_t>> members;  // per point, row indices in row order
};

void Normalise(Work& w) {
  std::map<std::pair<std::string, int>, std::array<double, 4>> range;  // idle min/max, ttf min/max
  for (const TrialRow& r : w.rows) {
    auto [it, fresh] = range.try_emplace({r.map, r.n}, std::array<double, 4>{r.idleness, r.idleness, r.ttf, r.ttf});
    auto& g = it->second;
    g[0] = std::min(g[0], r.idleness);
    g[1] = std::max(g[1], r.idleness);
    g[2] = std::min(g[2], r.ttf);
    g[3] = std::max(g[3], r.ttf);
  }
  for (const TrialRow& r : w.rows) {
    const auto& g = range.at({r.map, r.n});
    w.idle.push_back(MinMaxNormalise(r.idleness, g[0], g[1]));
    w.ttf.push_back(MinMaxNormalise(r.ttf, g[2], g[3]));
  }
}

PairSample SampleOf(const Work& w, const std::vector<std::size_t>& rows) {
  PairSample s;
  for (std::size_t i : rows) {
    s.idleness.push_back(w.idle[i]);
    s.ttf.push_back(w.ttf[i]);
  }
  return s;
}

// The comparison of a point's rows with the knee's within one slice.
void Compare(const Work& w, const std::vector<std::size_t>& mine, const std::vector<std::size_t>& knee,
             AdaptiveSlice& s) {
  const PairSample a = SampleOf(w, mine), b = SampleOf(w, knee);
  s.trials = static_cast<int>(mine.size());
  s.knee_trials = static_cast<int>(knee.size());
  s.median_idleness = Median(a.idleness);
  s.median_ttf = Median(a.ttf);
  s.knee_idleness = Median(b.idleness);
  s.knee_ttf = Median(b.ttf);
  int found = 0, knee_found = 0;
  for (std::size_t i : mine) found += w.rows[i].found;
  for (std::size_t i : knee) knee_found += w.rows[i].found;
  s.success = mine.empty() ? kNaN : static_cast<double>(found) / mine.size();
  s.knee_success = knee.empty() ? kNaN : static_cast<double>(knee_found) / knee.size();
  s.idleness_test = MannWhitneyU(a.idleness, b.idleness);
  s.ttf_test = MannWhitneyU(a.ttf, b.ttf);
}

// The best point of each policy per PM: the highest dominance rate (the
// observed dominance without a bootstrap), then the nearest the origin.
void ChooseBest(AdaptiveStudy& st, const std::vector<int>& knee_of_pm) {
  for (bool pm : {true, false}) {
    const int knee = knee_of_pm[pm ? 0 : 1];
    for (const std::string& policy : st.policies) {
      int best = -1;
      auto score = [&](const AdaptivePoint& p) {
        const double rate = st.bootstrap > 0 ? p.dominance_rate : (p.dominates_knee ? 1.0 : 0.0);
        return std::make_pair(-rate, std::hypot(p.median_idleness, p.median_ttf));
      };
      for (std::size_t i = 0; i < st.points.size(); ++i) {
        const AdaptivePoint& p = st.points[i];
        if (p.pm != pm || p.roles != policy) continue;
        if (best < 0 || score(p) < score(st.points[best])) best = static_cast<int>(i);
      }
      if (best >= 0 && knee >= 0) st.best.push_back({pm, policy, best, knee, 0, 0});
    }
  }
}

void SliceBest(AdaptiveStudy& st, const Work& w) {
  for (AdaptiveBest& b : st.best) {
    const auto& mine = w.members[b.point];
    const auto& knee = w.members[b.knee];
    // (map, N) slices, then range slices, then the (map, N, range) groups.
    std::map<std::pair<std::string, int>, std::pair<std::vector<std::size_t>, std::vector<std::size_t>>> by_map;
    std::map<std::pair<double, std::string>, std::pair<std::vector<std::size_t>, std::vector<std::size_t>>> by_range;
    std::map<std::tuple<std::string, int, double>, std::pair<std::vector<std::size_t>, std::vector<std::size_t>>> by_group;
    for (int side = 0; side < 2; ++side) {
      for (std::size_t i : side == 0 ? mine : knee) {
        const TrialRow& r = w.rows[i];
        auto pick = [side](auto& pair) -> std::vector<std::size_t>& { return side == 0 ? pair.first : pair.second; };
        pick(by_map[{r.map, r.n}]).push_back(i);
        pick(by_range[{RangeKey(r.comm_range), r.comm_range}]).push_back(i);
        pick(by_group[{r.map, r.n, RangeKey(r.comm_range)}]).push_back(i);
      }
    }
    for (const auto& [key, v] : by_map) {
      AdaptiveSlice s;
      s.pm = b.pm;
      s.roles = b.roles;
      s.point = b.point;
      s.map = key.first;
      s.n = key.second;
      Compare(w, v.first, v.second, s);
      st.slices.push_back(std::move(s));
    }
    for (const auto& [key, v] : by_range) {
      AdaptiveSlice s;
      s.pm = b.pm;
      s.roles = b.roles;
      s.point = b.point;
      s.comm_range = key.second;
      Compare(w, v.first, v.second, s);
      st.slices.push_back(std::move(s));
    }
    for (const auto& [key, v] : by_group) {
      if (v.first.empty() || v.second.empty()) continue;
      ++b.groups;
      const PairSample a = SampleOf(w, v.first), k = SampleOf(w, v.second);
      b.groups_dominated += Dominates(Median(a.idleness), Median(a.ttf), Median(k.idleness), Median(k.ttf));
    }
  }
}

// The paper's figure 3 is PSO's success by range per distribution: the
// static PSO points but All Patrol, and of each policy the PSO point with
// the highest success (then the highest dominance rate). Another algorithm
// stands in when the table has no PSO: the first knee's.
void SuccessByRange(AdaptiveStudy& st, const Work& w) {
  std::string alg = "pso";
  if (std::none_of(st.points.begin(), st.points.end(), [](const AdaptivePoint& p) { return p.algorithm == "pso"; })) {
    alg = st.best.empty() ? std::string() : st.points[st.best.front().knee].algorithm;
  }
  for (bool pm : {true, false}) {
    std::vector<int> shown;
    for (std::size_t i = 0; i < st.points.size(); ++i) {
      const AdaptivePoint& p = st.points[i];
      if (p.pm == pm && p.is_static() && p.algorithm == alg && p.distribution != Distribution::kAllPatrol) {
        shown.push_back(static_cast<int>(i));
      }
    }
    for (const std::string& policy : st.policies) {
      int best = -1;
      for (std::size_t i = 0; i < st.points.size(); ++i) {
        const AdaptivePoint& p = st.points[i];
        if (p.pm != pm || p.roles != policy || p.algorithm != alg) continue;
        const AdaptivePoint* b = best < 0 ? nullptr : &st.points[best];
        if (!b || p.success > b->success || (p.success == b->success && p.dominance_rate > b->dominance_rate)) {
          best = static_cast<int>(i);
        }
      }
      if (best >= 0) shown.push_back(best);
    }
    for (int point : shown) {
      std::map<std::pair<double, std::string>, std::pair<int, int>> by_range;
      for (std::size_t i : w.members[point]) {
        auto& c = by_range[{RangeKey(w.rows[i].comm_range), w.rows[i].comm_range}];
        ++c.first;
        c.second += w.rows[i].found;
      }
      for (const auto& [key, c] : by_range) st.success.push_back({pm, point, key.second, c.first, c.second});
    }
  }
}

// "a=1;b=2" as (name, value) pairs, in order.
std::vector<std::pair<std::string, std::string>> ConfigPairs(const std::string& config) {
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t start = 0; start < config.size();) {
    std::size_t end = config.find(';', start);
    if (end == std::string::npos) end = config.size();
    const std::string item = config.substr(start, end - start);
    const std::size_t eq = item.find('=');
    out.emplace_back(item.substr(0, eq), eq == std::string::npos ? "" : item.substr(eq + 1));
    start = end + 1;
  }
  return out;
}

void Label(AdaptiveStudy& st) {
  std::map<std::string, std::map<std::string, std::set<std::string>>> values;  // roles -> param -> values
  for (const AdaptivePoint& p : st.points) {
    for (const auto& [name, value] : ConfigPairs(p.role_config)) values[p.roles][name].insert(value);
  }
  for (AdaptivePoint& p : st.points) {
    if (p.is_static()) {
      p.label = AdaptivePointName(p);
      continue;
    }
    std::string varied;
    for (const auto& [name, value] : ConfigPairs(p.role_config)) {
      if (values[p.roles][name].size() > 1) varied += " " + name + "=" + value;
    }
    p.label = p.roles + varied + ", " + AlgorithmLabel(p.algorithm) + " from " + DistributionName(p.distribution);
  }
}

}  // namespace

AdaptiveStudy StudyAdaptive(std::span<const TrialRow> rows, const AdaptiveStudyOptions& o) {
  AdaptiveStudy st;
  st.source = o.source;
  st.trials = static_cast<int>(rows.size());
  st.bootstrap = std::max(0, o.bootstrap);
  std::set<std::string> seen;
  for (const TrialRow& r : rows) seen.insert(r.roles);
  st.policies = PolicyOrder(seen);

  Work w;
  w.rows = rows;
  Normalise(w);
  auto order_of = [&st](const std::string& roles) {
    if (roles == "static") return -1;
    return static_cast<int>(std::find(st.policies.begin(), st.policies.end(), roles) - st.policies.begin());
  };
  using Key = std::tuple<int, int, std::string, std::string, int>;  // !pm, policy order, config, algorithm, distribution
  std::map<Key, std::vector<std::size_t>> cells;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const TrialRow& r = rows[i];
    cells[{r.pm ? 0 : 1, order_of(r.roles), r.role_config, r.algorithm, static_cast<int>(DistributionOf(r.k, r.n))}]
        .push_back(i);
  }
  for (auto& [key, members] : cells) {
    AdaptivePoint p;
    const TrialRow& first = rows[members.front()];
    p.pm = first.pm;
    p.algorithm = first.algorithm;
    p.roles = first.roles;
    p.role_config = first.role_config;
    p.distribution = DistributionOf(first.k, first.n);
    p.trials = static_cast<int>(members.size());
    const PairSample s = SampleOf(w, members);
    p.median_idleness = Median(s.idleness);
    p.median_ttf = Median(s.ttf);
    int found = 0;
    double switches = 0;
    for (std::size_t i : members) {
      found += rows[i].found;
      switches += rows[i].role_switches;
    }
    p.success = static_cast<double>(found) / members.size();
    p.mean_switches = switches / members.size();
    st.points.push_back(std::move(p));
    w.members.push_back(std::move(members));
  }

  Label(st);
  std::vector<int> knee_of_pm = {-1, -1};
  for (bool pm : {true, false}) {
    std::vector<int> statics, adaptive;
    for (std::size_t i = 0; i < st.points.size(); ++i) {
      if (st.points[i].pm != pm) continue;
      (st.points[i].is_static() ? statics : adaptive).push_back(static_cast<int>(i));
    }
    if (statics.empty()) continue;
    // The paper's front and knee: TTF on x, idleness on y.
    std::vector<double> x, y;
    for (int i : statics) {
      x.push_back(st.points[i].median_ttf);
      y.push_back(st.points[i].median_idleness);
    }
    const Front f = ParetoFront(x, y);
    for (std::size_t q = 0; q < statics.size(); ++q) st.points[statics[q]].on_static_front = f.on_front[q];
    const int knee = statics[f.knee];
    st.points[knee].static_knee = true;
    knee_of_pm[pm ? 0 : 1] = knee;
    const AdaptivePoint& k = st.points[knee];
    const PairSample knee_sample = SampleOf(w, w.members[knee]);
    std::vector<PairSample> static_samples, candidate_samples;
    for (int i : statics) static_samples.push_back(SampleOf(w, w.members[i]));
    for (int i : adaptive) {
      AdaptivePoint& p = st.points[i];
      p.dominates_knee = Dominates(p.median_idleness, p.median_ttf, k.median_idleness, k.median_ttf);
      p.beyond_front = std::none_of(statics.begin(), statics.end(), [&](int s) {
        return Dominates(st.points[s].median_idleness, st.points[s].median_ttf, p.median_idleness, p.median_ttf);
      });
      candidate_samples.push_back(SampleOf(w, w.members[i]));
      p.idleness_test = MannWhitneyU(candidate_samples.back().idleness, knee_sample.idleness);
      p.ttf_test = MannWhitneyU(candidate_samples.back().ttf, knee_sample.ttf);
    }
    const DominanceRates rates = BootstrapDominance(static_samples, static_cast<int>(f.knee), candidate_samples,
                                                    st.bootstrap, DeriveSeed(o.seed, pm ? 1 : 2), o.threads);
    for (std::size_t q = 0; q < adaptive.size(); ++q) {
      st.points[adaptive[q]].dominance_rate = rates.dominance[q];
      st.points[adaptive[q]].front_rate = rates.front[q];
    }
  }
  ChooseBest(st, knee_of_pm);
  SliceBest(st, w);
  SuccessByRange(st, w);
  return st;
}

std::string AdaptivePointName(const AdaptivePoint& p) {
  const std::string alg = AlgorithmLabel(p.algorithm);
  if (p.is_static()) return alg + " " + DistributionName(p.distribution);
  std::string config = p.role_config;
  std::replace(config.begin(), config.end(), ';', ' ');
  return p.roles + (config.empty() ? "" : " " + config) + ", " + alg + " from " + DistributionName(p.distribution);
}

// --- the page ---

namespace {

std::string F(const char* fmt, double v) {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}
std::string H(const std::string& s) { return XmlEscape(s); }
std::string Pct(double v) { return F("%.1f%%", 100 * v); }
std::string P(double p) { return p < 1e-4 ? F("%.1e", p) : F("%.4f", p); }
std::string RangeLabel(const std::string& r) { return r == "global" ? r : r + " m"; }

// Okabe-Ito's colour-blind-safe colours; static is dark grey. A policy
// keeps its colour by its place in the study's policy order.
const char* kPolicyColors[] = {"#0072B2", "#E69F00", "#009E73", "#CC79A7", "#D55E00", "#56B4E9", "#F0E442"};
constexpr const char* kStaticColor = "#555555";
constexpr const char* kKneeColor = "#e00000";
// The static distributions of the success figure, lighter to darker.
const char* kStaticShades[] = {"#bbbbbb", "#a0a0a0", "#808080", "#555555", "#222222"};
constexpr Marker kDistMarker[] = {Marker::kCircle, Marker::kSquare, Marker::kDiamond, Marker::kTriangleUp,
                                  Marker::kTriangleDown};

std::string PolicyColor(const AdaptiveStudy& st, const std::string& roles) {
  if (roles == "static") return kStaticColor;
  const auto it = std::find(st.policies.begin(), st.policies.end(), roles);
  return kPolicyColors[(it - st.policies.begin()) % 7];
}

bool IsBest(const AdaptiveStudy& st, int i) {
  return std::any_of(st.best.begin(), st.best.end(), [i](const AdaptiveBest& b) { return b.point == i; });
}

// One PM's points; `zoom` crops to twice the knee's medians, where the
// points that could beat it lie.
std::string ParetoFigure(const AdaptiveStudy& st, bool pm, bool zoom) {
  std::vector<int> pts;
  for (std::size_t i = 0; i < st.points.size(); ++i) {
    if (st.points[i].pm == pm) pts.push_back(static_cast<int>(i));
  }
  if (pts.empty()) return "";
  // As the paper's figure, the axis leaves out what lies near TTF 1 (All
  // Patrol without anyone to search), when there is something else to show.
  double x_max = 0, y_max = 0;
  for (int i : pts) {
    const AdaptivePoint& p = st.points[i];
    if (p.median_ttf < 0.9) x_max = std::max(x_max, p.median_ttf);
  }
  if (x_max == 0) x_max = 1;
  double xr = x_max * 1.1;
  const AdaptivePoint* the_knee = nullptr;
  for (int i : pts) {
    if (st.points[i].static_knee) the_knee = &st.points[i];
  }
  if (zoom && the_knee && the_knee->median_ttf > 0 && the_knee->median_idleness > 0) {
    xr = std::min(xr, 2 * the_knee->median_ttf);
  } else if (zoom) {
    return "";
  }
  int cut = 0;
  for (int i : pts) {
    const AdaptivePoint& p = st.points[i];
    if (p.median_ttf > xr || (zoom && p.median_idleness > 2 * the_knee->median_idleness)) {
      ++cut;
      continue;
    }
    y_max = std::max(y_max, p.median_idleness);
  }
  const double yr = zoom ? 2 * the_knee->median_idleness : y_max > 0 ? y_max * 1.25 : 1;
  SvgChart c(std::string("adaptive-pm-") + PmText(pm) + (zoom ? "-zoom" : ""), 760, 520,
             "PM = " + PmText(pm) + (zoom ? ": around the static knee" : ": static splits and adaptive policies"));
  c.SetX(-0.02 * xr, xr, "median normalised TTF (0 = best)", NiceTicks(0, xr));
  c.SetY(-0.03 * yr, yr, "median normalised idleness (0 = best)", NiceTicks(0, yr));
  // The static front, then the adaptive points under the static ones.
  std::vector<std::pair<double, double>> front;
  for (int i : pts) {
    if (st.points[i].on_static_front) front.emplace_back(st.points[i].median_ttf, st.points[i].median_idleness);
  }
  std::sort(front.begin(), front.end());
  std::vector<double> fx, fy;
  for (const auto& [x, y] : front) {
    fx.push_back(x);
    fy.push_back(y);
  }
  c.AddLine(fx, fy, kStaticColor, true, 1.5);
  const AdaptivePoint* knee = nullptr;
  for (int pass = 0; pass < 3; ++pass) {  // adaptive, static, best adaptive on top
    for (int i : pts) {
      const AdaptivePoint& p = st.points[i];
      const bool best = IsBest(st, i);
      if ((pass == 0 && (p.is_static() || best)) || (pass == 1 && !p.is_static()) || (pass == 2 && !best)) continue;
      std::string tip = p.label + ": TTF " + F("%.3f", p.median_ttf) + ", idleness " +
                        F("%.4f", p.median_idleness) + ", " + std::to_string(p.trials) + " trials";
      if (!p.is_static() && st.bootstrap > 0) {
        tip += ", P(dominates the knee) " + Pct(p.dominance_rate) + ", P(on or beyond the front) " + Pct(p.front_rate);
      }
      if (p.static_knee) knee = &p;
      const double size = p.is_static() ? 6 : best ? 7 : 3.5;
      c.AddMarker(p.median_ttf, p.median_idleness, kDistMarker[static_cast<int>(p.distribution)],
                  PolicyColor(st, p.roles), tip, "data-point=\"" + H(p.label) + "\"", size);
    }
  }
  if (knee) {
    c.AddRing(knee->median_ttf, knee->median_idleness, kKneeColor);
    if (zoom) {  // the knee's quadrant: what dominates it lies inside
      const double kx[] = {0, knee->median_ttf, knee->median_ttf};
      const double ky[] = {knee->median_idleness, knee->median_idleness, 0};
      c.AddLine(kx, ky, kKneeColor, true, 1);
    } else {
      c.SetCornerNote("static knee: " + knee->label, kKneeColor);
    }
  }
  std::vector<LegendEntry> legend;
  legend.push_back({"static", kStaticColor, false, false, Marker::kCircle});
  for (const std::string& s : st.policies) legend.push_back({s, PolicyColor(st, s), false, false, Marker::kCircle});
  for (int d = 0; d < kDistributionCount; ++d) {
    legend.push_back({DistributionName(static_cast<Distribution>(d)), "#bbbbbb", false, false, kDistMarker[d]});
  }
  legend.push_back({"static front", kStaticColor, true, true, Marker::kCircle});
  legend.push_back({"static knee", kKneeColor, false, false, Marker::kCircle, true});
  c.SetLegend(std::move(legend));
  std::string out = "<figure>" + c.Svg();
  if (zoom) {
    out += "<figcaption>The same points up to twice the knee's medians on each axis: a point inside the knee's "
           "quadrant (red dashes) dominates it. " + std::to_string(cut) + " points lie outside. ";
  } else {
    out += "<figcaption>Colour: role policy (grey: static); shape: the initial split's distribution. Small marks "
           "are every adaptive configuration, large ones each policy's best point; one point is the median of one "
           "(algorithm, policy configuration, initial distribution) cell. ";
    if (cut > 0) {
      out += std::to_string(cut) + " point" + (cut > 1 ? "s lie" : " lies") +
             " beyond the right edge (TTF near 1: teams without a searcher). ";
    }
  }
  return out + "Hover a point for its values.</figcaption></figure>\n";
}

std::string SuccessFigure(const AdaptiveStudy& st, bool pm) {
  std::vector<std::string> ranges;
  for (const AdaptiveSuccess& s : st.success) {
    if (s.pm == pm && std::find(ranges.begin(), ranges.end(), s.comm_range) == ranges.end()) {
      ranges.push_back(s.comm_range);
    }
  }
  if (ranges.empty()) return "";
  std::sort(ranges.begin(), ranges.end(), [](const auto& a, const auto& b) { return RangeKey(a) < RangeKey(b); });
  std::vector<AxisTick> ticks;
  for (std::size_t i = 0; i < ranges.size(); ++i) ticks.push_back({static_cast<double>(i), RangeLabel(ranges[i])});
  const std::string alg = AlgorithmLabel(st.points[st.success.front().point].algorithm);
  SvgChart c(std::string("adaptive-success-pm-") + PmText(pm), 760, 380,
             alg + ", PM = " + PmText(pm) + ": search success rate by communication range");
  c.SetX(-0.3, ranges.size() - 0.7, "communication range", ticks);
  c.SetY(-0.04, 1.04, "share of trials that found the source",
         {{0, "0%"}, {0.2, "20%"}, {0.4, "40%"}, {0.6, "60%"}, {0.8, "80%"}, {1.0, "100%"}});
  std::vector<LegendEntry> legend;
  std::vector<int> shown;
  for (const AdaptiveSuccess& s : st.success) {
    if (s.pm == pm && std::find(shown.begin(), shown.end(), s.point) == shown.end()) shown.push_back(s.point);
  }
  for (int point : shown) {
    const AdaptivePoint& p = st.points[point];
    std::vector<double> x, y;
    for (const AdaptiveSuccess& s : st.success) {
      if (s.pm != pm || s.point != point) continue;
      const double xi = std::find(ranges.begin(), ranges.end(), s.comm_range) - ranges.begin();
      x.push_back(xi);
      y.push_back(s.rate());
      c.AddMarker(xi, s.rate(), kDistMarker[static_cast<int>(p.distribution)],
                  p.is_static() ? kStaticShades[static_cast<int>(p.distribution)] : PolicyColor(st, p.roles),
                  p.label + " at " + RangeLabel(s.comm_range) + ": " + Pct(s.rate()) + " (" +
                      std::to_string(s.found) + " of " + std::to_string(s.trials) + ")",
                  "", 4.5);
    }
    const std::string color = p.is_static() ? kStaticShades[static_cast<int>(p.distribution)] : PolicyColor(st, p.roles);
    c.AddLine(x, y, color, p.is_static(), 2);
    legend.push_back({p.is_static() ? std::string("static ") + DistributionName(p.distribution) : p.roles, color,
                      true, p.is_static()});
  }
  c.SetLegend(std::move(legend));
  return "<figure>" + c.Svg() + "</figure>\n";
}

std::string TestCell(const MannWhitneyResult& t) { return "<td>" + P(t.p) + "</td><td>" + F("%+.2f", t.rank_biserial) + "</td>"; }

const char* kStyle = R"css(
body{font-family:system-ui,sans-serif;max-width:1180px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:.92em}th,td{border:1px solid #ccc;padding:.25em .5em;text-align:right}
th{background:#f3f3f3}td.l,th.l{text-align:left}td.cfg{min-width:15em}td.yes{font-weight:700;background:#e8f4ea}td.no{color:#777}
caption{text-align:left;font-weight:600;padding:.3em 0}
details{margin:.5em 0 1.5em}summary{cursor:pointer;color:#0057a8}
h2{margin-top:2em;border-bottom:1px solid #ddd}figure{margin:1em 0}figcaption{font-size:.9em;color:#555;max-width:760px}
.note{color:#555;font-size:.92em;max-width:900px}.vs{color:#777;white-space:nowrap}
th{font-weight:600;vertical-align:bottom}
)css";

std::string Versus(const char* fmt, double mine, double knee) {
  return "<td>" + F(fmt, mine) + " <span class=\"vs\">vs " + F(fmt, knee) + "</span></td>";
}
std::string TestCell2(const MannWhitneyResult& t) {
  return "<td>" + P(t.p) + " <span class=\"vs\">(" + F("%+.2f", t.rank_biserial) + ")</span></td>";
}

std::string BestTable(const AdaptiveStudy& st) {
  std::string h =
      "<table><tr><th class=\"l\">policy</th><th>PM</th><th class=\"l\">best configuration</th>"
      "<th>P(dominates knee)</th><th>P(on or beyond front)</th><th>idleness vs knee's</th><th>TTF vs knee's</th>"
      "<th>MW p (r), idleness</th><th>MW p (r), TTF</th><th>success vs knee's</th><th>switches per trial</th>"
      "<th>groups dominated</th></tr>";
  for (const AdaptiveBest& b : st.best) {
    const AdaptivePoint& p = st.points[b.point];
    const AdaptivePoint& k = st.points[b.knee];
    const bool wins = st.bootstrap > 0 ? p.dominance_rate >= 0.95 : p.dominates_knee;
    h += "<tr><td class=\"l\">" + H(b.roles) + "</td><td>" + PmText(b.pm) + "</td><td class=\"l cfg\">" +
         H(p.label) + "</td><td class=\"" + (wins ? "yes" : "no") + "\">" +
         (st.bootstrap > 0 ? Pct(p.dominance_rate) : p.dominates_knee ? "yes" : "no") + "</td><td>" +
         (st.bootstrap > 0 ? Pct(p.front_rate) : p.beyond_front ? "yes" : "no") + "</td>" +
         Versus("%.4f", p.median_idleness, k.median_idleness) + Versus("%.3f", p.median_ttf, k.median_ttf) +
         TestCell2(p.idleness_test) + TestCell2(p.ttf_test) +
         "<td>" + Pct(p.success) + " <span class=\"vs\">vs " + Pct(k.success) + "</span></td><td>" +
         F("%.2f", p.mean_switches) + "</td><td>" + std::to_string(b.groups_dominated) + " of " +
         std::to_string(b.groups) + "</td></tr>";
  }
  return h + "</table>";
}

std::string PointsTable(const AdaptiveStudy& st, bool pm) {
  std::string h = "<details><summary>Every point (PM = " + PmText(pm) +
                  ")</summary><table><tr><th class=\"l\">point</th><th>trials</th><th>idleness</th><th>TTF</th>"
                  "<th>success</th><th>switches / trial</th><th>static front</th><th>P(dominates knee)</th>"
                  "<th>P(on/beyond front)</th><th>MW p (idleness)</th><th>r</th><th>MW p (TTF)</th><th>r</th></tr>";
  for (std::size_t i = 0; i < st.points.size(); ++i) {
    const AdaptivePoint& p = st.points[i];
    if (p.pm != pm) continue;
    h += "<tr><td class=\"l\">" + H(p.label) + "</td><td>" + std::to_string(p.trials) + "</td><td>" +
         F("%.4f", p.median_idleness) + "</td><td>" + F("%.3f", p.median_ttf) + "</td><td>" + Pct(p.success) +
         "</td><td>" + F("%.2f", p.mean_switches) + "</td>";
    if (p.is_static()) {
      h += std::string("<td>") + (p.static_knee ? "<b>knee</b>" : p.on_static_front ? "front" : "") +
           "</td><td></td><td></td><td></td><td></td><td></td><td></td>";
    } else {
      h += "<td></td><td>" + (st.bootstrap > 0 ? Pct(p.dominance_rate) : p.dominates_knee ? "yes" : "no") +
           "</td><td>" + (st.bootstrap > 0 ? Pct(p.front_rate) : p.beyond_front ? "yes" : "no") + "</td>" +
           TestCell(p.idleness_test) + TestCell(p.ttf_test);
    }
    h += "</tr>";
  }
  return h + "</table></details>\n";
}

std::string SliceTable(const AdaptiveStudy& st, const AdaptiveBest& b) {
  std::string h = "<table><caption>" + H(st.points[b.point].label) + " against the knee, " +
                  H(st.points[b.knee].label) +
                  "</caption><tr><th class=\"l\">slice</th><th>trials</th><th>idleness</th><th>knee's</th><th>TTF</th>"
                  "<th>knee's</th><th>MW p (idleness)</th><th>r</th><th>MW p (TTF)</th><th>r</th><th>success</th>"
                  "<th>knee's</th></tr>";
  for (const AdaptiveSlice& s : st.slices) {
    if (s.point != b.point || s.pm != b.pm) continue;
    const bool dom = Dominates(s.median_idleness, s.median_ttf, s.knee_idleness, s.knee_ttf);
    const std::string label = s.map.empty() ? "range " + RangeLabel(s.comm_range) : s.map + ", N = " + std::to_string(s.n);
    h += "<tr><td class=\"l" + std::string(dom ? " yes" : "") + "\">" + H(label) + "</td><td>" +
         std::to_string(s.trials) + " / " + std::to_string(s.knee_trials) + "</td><td>" + F("%.4f", s.median_idleness) +
         "</td><td>" + F("%.4f", s.knee_idleness) + "</td><td>" + F("%.3f", s.median_ttf) + "</td><td>" +
         F("%.3f", s.knee_ttf) + "</td>" + TestCell(s.idleness_test) + TestCell(s.ttf_test) + "<td>" +
         Pct(s.success) + "</td><td>" + Pct(s.knee_success) + "</td></tr>";
  }
  return h + "</table>";
}

}  // namespace

std::string BuildAdaptiveStudyPage(const AdaptiveStudy& st) {
  std::string h =
      "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>vigil: adaptive roles</title><style>";
  h += kStyle;
  h += "</style></head><body><h1>Adaptive roles against static splits</h1><p class=\"note\">" +
       std::to_string(st.trials) + " trials from " + H(st.source) + "; role policies: static";
  for (const std::string& s : st.policies) h += ", " + H(s);
  h += ". Idleness and TTF are normalised as the paper's Pareto analysis normalises them (min-max within each "
       "(map, N), over every trial of the table), and a point is the medians of one (algorithm, policy "
       "configuration, initial distribution) cell; the static points, front and knee are the paper's. "
       "Against each PM's static knee: the bootstrap share of " +
       std::to_string(st.bootstrap) +
       " resamples in which a point dominates it (≤ on both medians, &lt; on one), the share in which no static "
       "point dominates it (on or beyond the static front), and Mann-Whitney U tests on its trials against the "
       "knee's with the rank-biserial r (negative: lower, i.e. better). docs/ADAPTIVE.md says how to read it.</p>";
  h += "<h2>Each policy's best point against the static knee</h2><p class=\"note\">The best point of a policy is "
       "its configuration with the highest dominance rate (then the nearest the origin). A dominance rate of "
       "95% or more is marked. <i>Groups dominated</i>: the (map, N, range) groups in which its medians "
       "dominate the knee's. The p values are not corrected for the many configurations tried.</p>";
  h += BestTable(st);
  for (bool pm : {true, false}) {
    const std::string fig = ParetoFigure(st, pm, false);
    if (fig.empty()) continue;
    h += "<h2>PM = " + PmText(pm) + "</h2>" + fig + ParetoFigure(st, pm, true) + PointsTable(st, pm);
  }
  if (!st.best.empty()) {
    h += "<h2>Where: each best point by (map, N) and by range</h2><p class=\"note\">Within each slice, the best "
         "point's trials against the knee's (trials: its / the knee's); a slice whose medians dominate the knee's "
         "is marked.</p>";
    for (const AdaptiveBest& b : st.best) {
      h += "<details" + std::string(b.pm ? " open" : "") + "><summary>" + H(b.roles) + ", PM = " + PmText(b.pm) +
           "</summary>" + SliceTable(st, b) + "</details>";
    }
  }
  if (!st.success.empty()) {
    h += "<h2>Success rate by communication range</h2><p class=\"note\">As the paper's figure 3: the share of "
         "PSO's trials that found the source, for each static distribution (dashed, grey) and for each policy its "
         "PSO configuration of the highest success (solid).</p>";
    for (bool pm : {true, false}) h += SuccessFigure(st, pm);
  }
  h += "</body></html>\n";
  return h;
}

std::string AdaptiveStudyJson(const AdaptiveStudy& st) {
  using nlohmann::json;
  auto num = [](double v) { return std::isnan(v) ? json(nullptr) : json(v); };
  auto test = [&num](const MannWhitneyResult& t) {
    return json{{"n1", t.n1}, {"n2", t.n2}, {"u1", t.u1}, {"p", num(t.p)}, {"rank_biserial", num(t.rank_biserial)}};
  };
  json j;
  j["source"] = st.source;
  j["trials"] = st.trials;
  j["bootstrap"] = st.bootstrap;
  j["policies"] = st.policies;
  j["points"] = json::array();
  for (const AdaptivePoint& p : st.points) {
    json o{{"pm", p.pm},
           {"algorithm", p.algorithm},
           {"roles", p.roles},
           {"role_config", p.role_config},
           {"distribution", DistributionName(p.distribution)},
           {"name", AdaptivePointName(p)},
           {"label", p.label},
           {"trials", p.trials},
           {"median_idleness", num(p.median_idleness)},
           {"median_ttf", num(p.median_ttf)},
           {"success", num(p.success)},
           {"mean_switches", num(p.mean_switches)}};
    if (p.is_static()) {
      o["on_static_front"] = p.on_static_front;
      o["static_knee"] = p.static_knee;
    } else {
      o["dominates_knee"] = p.dominates_knee;
      o["beyond_front"] = p.beyond_front;
      o["dominance_rate"] = num(st.bootstrap > 0 ? p.dominance_rate : kNaN);
      o["front_rate"] = num(st.bootstrap > 0 ? p.front_rate : kNaN);
      o["idleness_test"] = test(p.idleness_test);
      o["ttf_test"] = test(p.ttf_test);
    }
    j["points"].push_back(std::move(o));
  }
  j["best"] = json::array();
  for (const AdaptiveBest& b : st.best) {
    j["best"].push_back({{"pm", b.pm}, {"roles", b.roles}, {"point", b.point}, {"knee", b.knee},
                         {"groups", b.groups}, {"groups_dominated", b.groups_dominated}});
  }
  j["slices"] = json::array();
  for (const AdaptiveSlice& s : st.slices) {
    j["slices"].push_back({{"pm", s.pm}, {"roles", s.roles}, {"point", s.point}, {"map", s.map}, {"n", s.n},
                           {"comm_range", s.comm_range}, {"trials", s.trials}, {"knee_trials", s.knee_trials},
                           {"median_idleness", num(s.median_idleness)}, {"median_ttf", num(s.median_ttf)},
                           {"knee_idleness", num(s.knee_idleness)}, {"knee_ttf", num(s.knee_ttf)},
                           {"success", num(s.success)}, {"knee_success", num(s.knee_success)},
                           {"idleness_test", test(s.idleness_test)}, {"ttf_test", test(s.ttf_test)}});
  }
  j["success"] = json::array();
  for (const AdaptiveSuccess& s : st.success) {
    j["success"].push_back({{"pm", s.pm}, {"point", s.point}, {"comm_range", s.comm_range}, {"trials", s.trials},
                            {"found", s.found}});
  }
  return j.dump(2) + "\n";
}

}  // namespace vigil
