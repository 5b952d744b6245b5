#include "core/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <numeric>
#include <thread>
#include <tuple>

#include "core/random.h"

namespace vigil {

const char* UnitName(AnalysisUnit u) { return u == AnalysisUnit::kConfiguration ? "configuration" : "trial"; }
const char* AggregateName(Aggregate a) { return a == Aggregate::kMean ? "mean" : "median"; }

const char* DistributionName(Distribution d) {
  switch (d) {
    case Distribution::kAllPatrol:
      return "All Patrol";
    case Distribution::kPatrolSkew:
      return "Patrol Skew";
    case Distribution::kHalf:
      return "50/50";
    case Distribution::kSearchSkew:
      return "Search Skew";
    case Distribution::kAllSearch:
      return "All Search";
  }
  return "?";
}

Distribution DistributionOf(int k, int n) {
  if (k <= 0) return Distribution::kAllPatrol;
  if (k >= n) return Distribution::kAllSearch;
  if (2 * k == n) return Distribution::kHalf;
  return 2 * k < n ? Distribution::kPatrolSkew : Distribution::kSearchSkew;
}

double MinMaxNormalise(double v, double min, double max) {
  return max > min ? (v - min) / (max - min) : 0.0;
}

Front ParetoFront(std::span<const double> x, std::span<const double> y) {
  Front f;
  const std::size_t n = x.size();
  f.on_front.assign(n, true);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n && f.on_front[i]; ++j) {
      if (x[j] <= x[i] && y[j] <= y[i] && (x[j] < x[i] || y[j] < y[i])) f.on_front[i] = false;
    }
  }
  double best = INFINITY;
  for (std::size_t i = 0; i < n; ++i) {
    if (!f.on_front[i]) continue;
    const double d = std::hypot(x[i], y[i]);
    if (d < best) {
      best = d;
      f.knee = static_cast<int>(i);
    }
  }
  return f;
}

namespace {

// Communication ranges in numeric order, "global" last.
double RangeKey(const std::string& r) { return r == "global" ? INFINITY : std::strtod(r.c_str(), nullptr); }

// One (algorithm, distribution, PM) cell: its trials' normalised values,
// and for the bootstrap the values sorted with each trial's rank in them.
struct Stratum {
  std::string algorithm;
  Distribution distribution;
  bool pm;
  std::vector<double> idle, ttf;  // normalised, trial order
  int trials = 0;                  // trials behind the values
  double median_idle = 0, median_ttf = 0;  // of idle and ttf (step 3)
  std::vector<double> idle_sorted, ttf_sorted;
  std::vector<std::uint32_t> idle_rank, ttf_rank;
};

// Indices of points belonging to each front: per PM (all algorithms), and
// per (PM, algorithm).
struct FrontGroups {
  std::vector<std::vector<int>> by_pm;
  std::vector<std::vector<int>> by_algorithm;
};

FrontGroups Groups(const std::vector<Stratum>& cells) {
  FrontGroups g;
  std::map<bool, std::vector<int>> pm;
  std::map<std::pair<bool, std::string>, std::vector<int>> alg;
  for (int i = 0; i < static_cast<int>(cells.size()); ++i) {
    pm[cells[i].pm].push_back(i);
    alg[{cells[i].pm, cells[i].algorithm}].push_back(i);
  }
  for (auto& [_, v] : pm) g.by_pm.push_back(v);
  for (auto& [_, v] : alg) g.by_algorithm.push_back(v);
  return g;
}

// Marks front membership and knees of `members` given medians.
void MarkFront(const std::vector<int>& members, const std::vector<double>& mx, const std::vector<double>& my,
               std::vector<std::uint32_t>& front_count, std::vector<std::uint32_t>& knee_count) {
  std::vector<double> x, y;
  for (int i : members) {
    x.push_back(mx[i]);
    y.push_back(my[i]);
  }
  const Front f = ParetoFront(x, y);
  for (std::size_t q = 0; q < members.size(); ++q) {
    if (f.on_front[q]) ++front_count[members[q]];
  }
  if (f.knee >= 0) ++knee_count[members[f.knee]];
}

}  // namespace

std::vector<TrialRow> AggregateConfigurations(std::span<const TrialRow> rows, Aggregate aggregate) {
  // Keyed by every parameter but the repeat (and the seed, which follows
  // from the repeat); ranges compare numerically so 1.5 sorts before 10.
  using Key = std::tuple<std::string, int, int, std::string, double, std::string, bool, std::string>;
  struct Values {
    std::vector<double> idle, ttf;
    int found = 0;
    const TrialRow* first = nullptr;
  };
  std::map<Key, Values> configs;
  for (const TrialRow& r : rows) {
    Values& v = configs[{r.map, r.n, r.k, r.algorithm, RangeKey(r.comm_range), r.comm_range, r.pm, r.source}];
    if (!v.first) v.first = &r;
    v.idle.push_back(r.idleness);
    v.ttf.push_back(r.ttf);
    v.found += r.found;
  }
  auto value = [aggregate](std::vector<double>& x) {
    if (aggregate == Aggregate::kMedian) return MedianInPlace(x);
    // Summed in sorted order so the mean does not depend on the order the
    // repeats arrived in (a running sweep's results come in any order).
    std::sort(x.begin(), x.end());
    return std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
  };
  std::vector<TrialRow> out;
  out.reserve(configs.size());
  for (auto& [_, v] : configs) {
    TrialRow c = *v.first;
    const int repeats = static_cast<int>(v.idle.size());
    c.repeat = repeats;
    c.seed = 0;
    c.idleness = value(v.idle);
    c.ttf = value(v.ttf);
    c.found = 2 * v.found > repeats;
    out.push_back(std::move(c));
  }
  return out;
}

namespace {

// The rows every step runs on: the trials, or under the configuration unit
// one row per configuration (AggregateConfigurations), each standing for
// its repeats. The paper's analysis is of fixed roles, where k is the
// distribution: trials run under another role policy are left out and
// counted (report/adaptive_study.h sets them beside the static ones). Not
// copied or moved: `rows` may view `aggregated` or `fixed_roles`.
struct Units {
  Units(std::span<const TrialRow> input, AnalysisUnit unit, Aggregate aggregate)
      : by_config(unit == AnalysisUnit::kConfiguration) {
    const auto is_static = [](const TrialRow& r) { return r.roles == "static"; };
    if (!std::all_of(input.begin(), input.end(), is_static)) {
      for (const TrialRow& r : input) {
        if (is_static(r)) {
          fixed_roles.push_back(r);
        } else {
          ++adaptive;
        }
      }
      input = fixed_roles;
    }
    if (by_config) aggregated = AggregateConfigurations(input, aggregate);
    rows = by_config ? std::span<const TrialRow>(aggregated) : input;
  }
  Units(const Units&) = delete;
  Units& operator=(const Units&) = delete;

  int Weight(const TrialRow& r) const { return by_config ? r.repeat : 1; }  // trials a row stands for

  bool by_config;
  int adaptive = 0;  // trials left out: run under a role policy other than static
  std::vector<TrialRow> fixed_roles;
  std::vector<TrialRow> aggregated;
  std::span<const TrialRow> rows;
};

using GroupRanges = std::map<std::pair<std::string, int>, GroupRange>;

// Step 1: the extremes of idleness and TTF per (map, N).
GroupRanges RangesOf(const Units& units) {
  GroupRanges ranges;
  for (const TrialRow& r : units.rows) {
    auto [it, fresh] = ranges.try_emplace({r.map, r.n});
    GroupRange& g = it->second;
    if (fresh) g = {r.map, r.n, 0, 0, r.idleness, r.idleness, r.ttf, r.ttf};
    g.trials += units.Weight(r);
    ++g.units;
    g.idleness_min = std::min(g.idleness_min, r.idleness);
    g.idleness_max = std::max(g.idleness_max, r.idleness);
    g.ttf_min = std::min(g.ttf_min, r.ttf);
    g.ttf_max = std::max(g.ttf_max, r.ttf);
  }
  return ranges;
}

// A row's values normalised within its (map, N), and its distribution.
struct Normalised {
  double idle = 0, ttf = 0;
  Distribution distribution = Distribution::kAllPatrol;
};

// Steps 1-2: every row normalised and labelled, in row order.
std::vector<Normalised> Normalise(const Units& units, const GroupRanges& ranges) {
  std::vector<Normalised> out;
  out.reserve(units.rows.size());
  for (const TrialRow& r : units.rows) {
    const GroupRange& g = ranges.at({r.map, r.n});
    out.push_back({MinMaxNormalise(r.idleness, g.idleness_min, g.idleness_max),
                   MinMaxNormalise(r.ttf, g.ttf_min, g.ttf_max), DistributionOf(r.k, r.n)});
  }
  return out;
}

// The order of cells: PM true first, then algorithm and distribution.
using CellKey = std::tuple<bool, std::string, int>;
struct CellOrder {
  bool operator()(const CellKey& a, const CellKey& b) const {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) > std::get<0>(b);
    return std::tie(std::get<1>(a), std::get<2>(a)) < std::tie(std::get<1>(b), std::get<2>(b));
  }
};

// Step 3: the (algorithm, distribution, PM) cells in CellOrder, with their
// medians.
std::vector<Stratum> Cells(const Units& units, const std::vector<Normalised>& norm) {
  std::map<CellKey, Stratum, CellOrder> by_key;
  for (std::size_t i = 0; i < units.rows.size(); ++i) {
    const TrialRow& r = units.rows[i];
    Stratum& c = by_key[{r.pm, r.algorithm, static_cast<int>(norm[i].distribution)}];
    c.algorithm = r.algorithm;
    c.distribution = norm[i].distribution;
    c.pm = r.pm;
    c.idle.push_back(norm[i].idle);
    c.ttf.push_back(norm[i].ttf);
    c.trials += units.Weight(r);
  }
  std::vector<Stratum> cells;
  for (auto& [_, c] : by_key) {
    std::vector<double> a = c.idle, b = c.ttf;
    c.median_idle = MedianInPlace(a);
    c.median_ttf = MedianInPlace(b);
    cells.push_back(std::move(c));
  }
  return cells;
}

// Step 4: the cells as points, marked on the fronts of their medians.
std::vector<ParetoPoint> Points(const std::vector<Stratum>& cells, const FrontGroups& groups) {
  const std::size_t nc = cells.size();
  std::vector<double> mx(nc), my(nc);
  for (std::size_t i = 0; i < nc; ++i) {
    mx[i] = cells[i].median_idle;
    my[i] = cells[i].median_ttf;
  }
  std::vector<std::uint32_t> front(nc, 0), knee(nc, 0), afront(nc, 0), aknee(nc, 0);
  for (const auto& m : groups.by_pm) MarkFront(m, mx, my, front, knee);
  for (const auto& m : groups.by_algorithm) MarkFront(m, mx, my, afront, aknee);
  std::vector<ParetoPoint> points;
  for (std::size_t i = 0; i < nc; ++i) {
    ParetoPoint p;
    p.algorithm = cells[i].algorithm;
    p.distribution = cells[i].distribution;
    p.pm = cells[i].pm;
    p.trials = cells[i].trials;
    p.units = static_cast<int>(cells[i].idle.size());
    p.median_idleness = mx[i];
    p.median_ttf = my[i];
    p.on_front = front[i];
    p.knee = knee[i];
    p.on_algorithm_front = afront[i];
    p.algorithm_knee = aknee[i];
    points.push_back(p);
  }
  return points;
}

// How often each cell was on a front and a knee, over some resamples.
struct Tally {
  explicit Tally(std::size_t cells) : front(cells), knee(cells), afront(cells), aknee(cells) {}
  std::vector<std::uint32_t> front, knee, afront, aknee;
};

// Step 5's resamples first, first + stride, ... into `tally`. Resample b
// draws from its own stream (DeriveSeed(seed, b)), so the counts do not
// depend on how the resamples are shared among threads.
void Resample(const std::vector<Stratum>& cells, const FrontGroups& groups, const AnalysisOptions& options,
              int first, int stride, Tally& tally) {
  const int nc = static_cast<int>(cells.size());
  std::vector<double> bx(nc), by(nc);
  std::vector<std::uint32_t> ci, ct;
  for (int b = first; b < options.bootstrap; b += stride) {
    Rng rng(DeriveSeed(options.seed, static_cast<std::uint64_t>(b)));
    for (int i = 0; i < nc; ++i) {
      const Stratum& c = cells[i];
      const std::size_t m = c.idle.size();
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
    for (const auto& m : groups.by_pm) MarkFront(m, bx, by, tally.front, tally.knee);
    for (const auto& m : groups.by_algorithm) MarkFront(m, bx, by, tally.afront, tally.aknee);
  }
}

// Step 5: the stratified bootstrap, on options.threads threads; sets the
// points' front and knee rates.
void Bootstrap(std::vector<Stratum>& cells, const FrontGroups& groups, const AnalysisOptions& options,
               std::vector<ParetoPoint>& points) {
  for (Stratum& c : cells) {
    RankValues(c.idle, c.idle_sorted, c.idle_rank);
    RankValues(c.ttf, c.ttf_sorted, c.ttf_rank);
  }
  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, std::max(1, options.bootstrap));
  std::vector<Tally> tallies(threads, Tally(cells.size()));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) {
    pool.emplace_back([&, t] { Resample(cells, groups, options, t, threads, tallies[t]); });
  }
  Resample(cells, groups, options, 0, threads, tallies[0]);
  for (auto& th : pool) th.join();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    std::uint64_t f = 0, k = 0, af = 0, ak = 0;
    for (const Tally& t : tallies) {
      f += t.front[i];
      k += t.knee[i];
      af += t.afront[i];
      ak += t.aknee[i];
    }
    const double n = options.bootstrap;
    points[i].front_rate = f / n;
    points[i].knee_rate = k / n;
    points[i].algorithm_front_rate = af / n;
    points[i].algorithm_knee_rate = ak / n;
  }
}

// Step 6: every pair of distributions within (PM, algorithm).
std::vector<RankTest> RankTests(const std::vector<Stratum>& cells, const FrontGroups& groups) {
  std::vector<RankTest> tests;
  for (const auto& members : groups.by_algorithm) {
    for (std::size_t a = 0; a < members.size(); ++a) {
      for (std::size_t b = a + 1; b < members.size(); ++b) {
        const Stratum& c1 = cells[members[a]];
        const Stratum& c2 = cells[members[b]];
        for (const char* metric : {"idleness", "ttf"}) {
          const bool idle = metric[0] == 'i';
          RankTest t;
          t.metric = metric;
          t.algorithm = c1.algorithm;
          t.pm = c1.pm;
          t.group1 = c1.distribution;
          t.group2 = c2.distribution;
          t.median1 = idle ? c1.median_idle : c1.median_ttf;
          t.median2 = idle ? c2.median_idle : c2.median_ttf;
          t.result = MannWhitneyU(idle ? c1.idle : c1.ttf, idle ? c2.idle : c2.ttf);
          tests.push_back(t);
        }
      }
    }
  }
  return tests;
}

// The normalised values of every (PM, algorithm, range, distribution),
// keyed by !pm so PM true comes first, as everywhere in the report, and
// ranges in numeric order.
struct RangeValues {
  std::vector<double> idle, ttf;
};
using RangeKeyed = std::map<std::tuple<bool, std::string, double, std::string, int>, RangeValues>;

RangeKeyed ByRange(const Units& units, const std::vector<Normalised>& norm) {
  RangeKeyed by_range;
  for (std::size_t i = 0; i < units.rows.size(); ++i) {
    const TrialRow& r = units.rows[i];
    RangeValues& v = by_range[{!r.pm, r.algorithm, RangeKey(r.comm_range), r.comm_range,
                               static_cast<int>(norm[i].distribution)}];
    v.idle.push_back(norm[i].idle);
    v.ttf.push_back(norm[i].ttf);
  }
  return by_range;
}

// Step 6 within each communication range as well: the paper's own U
// values fit these groups (docs/STATISTICS.md, "The paper's unit").
std::vector<RankTest> RangeRankTests(const RangeKeyed& by_range) {
  std::vector<RankTest> tests;
  for (auto a = by_range.begin(); a != by_range.end(); ++a) {
    for (auto b = std::next(a); b != by_range.end(); ++b) {
      const auto& [not_pm, alg, range_key, range, d1] = a->first;
      if (std::get<0>(b->first) != not_pm || std::get<1>(b->first) != alg || std::get<2>(b->first) != range_key ||
          std::get<3>(b->first) != range) {
        break;
      }
      for (const char* metric : {"idleness", "ttf"}) {
        const bool idle = metric[0] == 'i';
        RankTest t;
        t.metric = metric;
        t.algorithm = alg;
        t.pm = !not_pm;
        t.comm_range = range;
        t.group1 = static_cast<Distribution>(d1);
        t.group2 = static_cast<Distribution>(std::get<4>(b->first));
        std::vector<double> x = idle ? a->second.idle : a->second.ttf, y = idle ? b->second.idle : b->second.ttf;
        t.result = MannWhitneyU(x, y);
        t.median1 = MedianInPlace(x);
        t.median2 = MedianInPlace(y);
        tests.push_back(t);
      }
    }
  }
  return tests;
}

// Step 7: the success rate of every (algorithm, distribution, PM, range),
// sorted by PM (true first), algorithm, range (numeric), distribution.
std::vector<SuccessRate> SuccessRates(const Units& units, const std::vector<Normalised>& norm) {
  std::map<std::tuple<bool, std::string, int, std::string>, SuccessRate> success;
  for (std::size_t i = 0; i < units.rows.size(); ++i) {
    const TrialRow& r = units.rows[i];
    const Distribution d = norm[i].distribution;
    SuccessRate& s = success[{r.pm, r.algorithm, static_cast<int>(d), r.comm_range}];
    s.algorithm = r.algorithm;
    s.distribution = d;
    s.pm = r.pm;
    s.comm_range = r.comm_range;
    s.trials += units.Weight(r);
    ++s.units;
    s.found += r.found;
  }
  std::vector<SuccessRate> rates;
  for (auto& [_, s] : success) rates.push_back(s);
  std::stable_sort(rates.begin(), rates.end(), [](const SuccessRate& a, const SuccessRate& b) {
    if (a.pm != b.pm) return a.pm > b.pm;
    const double ra = RangeKey(a.comm_range), rb = RangeKey(b.comm_range);
    return std::tie(a.algorithm, ra, a.distribution) < std::tie(b.algorithm, rb, b.distribution);
  });
  return rates;
}

// Step 7: Fisher's exact test between the distributions of every (PM,
// algorithm, range).
std::vector<SuccessTest> SuccessTests(const std::vector<SuccessRate>& rates) {
  std::vector<SuccessTest> tests;
  for (std::size_t i = 0; i < rates.size(); ++i) {
    for (std::size_t j = i + 1; j < rates.size(); ++j) {
      const SuccessRate& a = rates[i];
      const SuccessRate& b = rates[j];
      if (a.pm != b.pm || a.algorithm != b.algorithm || a.comm_range != b.comm_range) continue;
      SuccessTest t;
      t.algorithm = a.algorithm;
      t.pm = a.pm;
      t.comm_range = a.comm_range;
      t.group1 = a.distribution;
      t.group2 = b.distribution;
      t.result = FisherExact(a.found, a.units - a.found, b.found, b.units - b.found);
      tests.push_back(t);
    }
  }
  return tests;
}

}  // namespace

AnalysisReport Analyze(std::span<const TrialRow> input, const AnalysisOptions& options) {
  AnalysisReport rep;
  rep.trials = static_cast<int>(input.size());
  rep.bootstrap = options.bootstrap;
  rep.seed = options.seed;
  rep.unit = options.unit;
  rep.aggregate = options.aggregate;
  const Units units(input, options.unit, options.aggregate);
  rep.units = static_cast<int>(units.rows.size());
  rep.adaptive_trials = units.adaptive;
  rep.trials -= units.adaptive;

  const GroupRanges ranges = RangesOf(units);  // step 1
  for (const auto& [_, g] : ranges) rep.groups.push_back(g);
  const std::vector<Normalised> norm = Normalise(units, ranges);  // steps 1-2
  std::vector<Stratum> cells = Cells(units, norm);                // step 3
  const FrontGroups groups = Groups(cells);
  rep.points = Points(cells, groups);  // step 4
  if (options.bootstrap > 0 && !cells.empty()) Bootstrap(cells, groups, options, rep.points);  // step 5
  rep.rank_tests = RankTests(cells, groups);  // step 6
  rep.range_rank_tests = RangeRankTests(ByRange(units, norm));
  rep.success = SuccessRates(units, norm);  // step 7
  rep.success_tests = SuccessTests(rep.success);
  return rep;
}

std::vector<ConfigurationPoint> ConfigurationPoints(std::span<const TrialRow> input, AnalysisUnit unit,
                                                    Aggregate aggregate) {
  // Under the configuration unit, each configuration is one row: its
  // "median" is that row's value and the extremes are the configurations'.
  const Units units(input, unit, aggregate);
  const std::vector<Normalised> norm = Normalise(units, RangesOf(units));
  // The key orders as the result is sorted: PM true first (hence !pm).
  using Key = std::tuple<bool, std::string, std::string, int, int, double, std::string, std::string>;
  struct Values {
    std::vector<double> idle, ttf;
    int trials = 0;
  };
  std::map<Key, Values> configs;
  for (std::size_t i = 0; i < units.rows.size(); ++i) {
    const TrialRow& r = units.rows[i];
    Values& v = configs[{!r.pm, r.algorithm, r.map, r.n, r.k, RangeKey(r.comm_range), r.comm_range, r.source}];
    v.idle.push_back(norm[i].idle);
    v.ttf.push_back(norm[i].ttf);
    v.trials += units.Weight(r);
  }
  std::vector<ConfigurationPoint> out;
  out.reserve(configs.size());
  for (auto& [key, v] : configs) {
    ConfigurationPoint p;
    p.pm = !std::get<0>(key);
    p.algorithm = std::get<1>(key);
    p.map = std::get<2>(key);
    p.n = std::get<3>(key);
    p.k = std::get<4>(key);
    p.comm_range = std::get<6>(key);
    p.source = std::get<7>(key);
    p.distribution = DistributionOf(p.k, p.n);
    p.trials = v.trials;
    p.median_idleness = MedianInPlace(v.idle);
    p.median_ttf = MedianInPlace(v.ttf);
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace vigil
