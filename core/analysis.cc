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
  std::vector<double> idle_sorted, ttf_sorted;
  std::vector<std::uint32_t> idle_rank, ttf_rank;
};

void Rank(const std::vector<double>& v, std::vector<double>& sorted, std::vector<std::uint32_t>& rank) {
  std::vector<std::uint32_t> order(v.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return v[a] < v[b]; });
  sorted.resize(v.size());
  rank.resize(v.size());
  for (std::size_t r = 0; r < order.size(); ++r) {
    sorted[r] = v[order[r]];
    rank[order[r]] = static_cast<std::uint32_t>(r);
  }
}

// The median of a resample given how many times each rank was drawn.
double MedianFromCounts(const std::vector<std::uint32_t>& counts, const std::vector<double>& sorted) {
  const std::size_t m = sorted.size();
  const std::size_t lo = (m - 1) / 2, hi = m / 2;  // 0-based positions of the middle
  std::size_t seen = 0;
  double a = 0;
  bool have_a = false;
  for (std::size_t r = 0; r < m; ++r) {
    seen += counts[r];
    if (!have_a && seen > lo) {
      a = sorted[r];
      have_a = true;
    }
    if (seen > hi) return (a + sorted[r]) / 2;
  }
  return a;
}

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

AnalysisReport Analyze(std::span<const TrialRow> input, const AnalysisOptions& options) {
  AnalysisReport rep;
  rep.trials = static_cast<int>(input.size());
  rep.bootstrap = options.bootstrap;
  rep.seed = options.seed;
  rep.unit = options.unit;
  rep.aggregate = options.aggregate;
  // Under the configuration unit every step below runs on one row per
  // configuration; `weight` is how many trials a row stands for.
  std::vector<TrialRow> aggregated;
  const bool by_config = options.unit == AnalysisUnit::kConfiguration;
  if (by_config) aggregated = AggregateConfigurations(input, options.aggregate);
  const std::span<const TrialRow> rows = by_config ? std::span<const TrialRow>(aggregated) : input;
  auto weight = [by_config](const TrialRow& r) { return by_config ? r.repeat : 1; };
  rep.units = static_cast<int>(rows.size());

  // Step 1: min-max per (map, N).
  std::map<std::pair<std::string, int>, GroupRange> ranges;
  for (const TrialRow& r : rows) {
    auto [it, fresh] = ranges.try_emplace({r.map, r.n});
    GroupRange& g = it->second;
    if (fresh) {
      g = {r.map, r.n, 0, 0, r.idleness, r.idleness, r.ttf, r.ttf};
    }
    g.trials += weight(r);
    ++g.units;
    g.idleness_min = std::min(g.idleness_min, r.idleness);
    g.idleness_max = std::max(g.idleness_max, r.idleness);
    g.ttf_min = std::min(g.ttf_min, r.ttf);
    g.ttf_max = std::max(g.ttf_max, r.ttf);
  }
  for (const auto& [_, g] : ranges) rep.groups.push_back(g);

  // Steps 2-3: cells, PM true first, then algorithm and distribution.
  using CellKey = std::tuple<bool, std::string, int>;
  auto cell_order = [](const CellKey& a, const CellKey& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) > std::get<0>(b);
    return std::tie(std::get<1>(a), std::get<2>(a)) < std::tie(std::get<1>(b), std::get<2>(b));
  };
  std::map<CellKey, Stratum, decltype(cell_order)> by_key(cell_order);
  std::map<std::tuple<bool, std::string, int, std::string>, SuccessRate> success;
  // Step 6 per communication range: the normalised values of every
  // (PM, algorithm, range, distribution): keyed by !pm so PM true comes
  // first, as everywhere in the report, and ranges in numeric order.
  struct Values {
    std::vector<double> idle, ttf;
  };
  std::map<std::tuple<bool, std::string, double, std::string, int>, Values> by_range;
  for (const TrialRow& r : rows) {
    const GroupRange& g = ranges.at({r.map, r.n});
    const Distribution d = DistributionOf(r.k, r.n);
    Stratum& c = by_key[{r.pm, r.algorithm, static_cast<int>(d)}];
    c.algorithm = r.algorithm;
    c.distribution = d;
    c.pm = r.pm;
    c.idle.push_back(MinMaxNormalise(r.idleness, g.idleness_min, g.idleness_max));
    c.ttf.push_back(MinMaxNormalise(r.ttf, g.ttf_min, g.ttf_max));
    c.trials += weight(r);
    Values& v = by_range[{!r.pm, r.algorithm, RangeKey(r.comm_range), r.comm_range, static_cast<int>(d)}];
    v.idle.push_back(c.idle.back());
    v.ttf.push_back(c.ttf.back());
    SuccessRate& s = success[{r.pm, r.algorithm, static_cast<int>(d), r.comm_range}];
    s.algorithm = r.algorithm;
    s.distribution = d;
    s.pm = r.pm;
    s.comm_range = r.comm_range;
    s.trials += weight(r);
    ++s.units;
    s.found += r.found;
  }
  std::vector<Stratum> cells;
  for (auto& [_, c] : by_key) cells.push_back(std::move(c));
  const int nc = static_cast<int>(cells.size());
  std::vector<double> mx(nc), my(nc);
  for (int i = 0; i < nc; ++i) {
    std::vector<double> a = cells[i].idle, b = cells[i].ttf;
    mx[i] = MedianInPlace(a);
    my[i] = MedianInPlace(b);
  }

  // Step 4.
  const FrontGroups groups = Groups(cells);
  std::vector<std::uint32_t> front(nc, 0), knee(nc, 0), afront(nc, 0), aknee(nc, 0);
  for (const auto& m : groups.by_pm) MarkFront(m, mx, my, front, knee);
  for (const auto& m : groups.by_algorithm) MarkFront(m, mx, my, afront, aknee);
  for (int i = 0; i < nc; ++i) {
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
    rep.points.push_back(p);
  }

  // Step 5: stratified bootstrap. Resample b draws from its own stream
  // (DeriveSeed(seed, b)), so the counts do not depend on the thread count.
  if (options.bootstrap > 0 && nc > 0) {
    for (Stratum& c : cells) {
      Rank(c.idle, c.idle_sorted, c.idle_rank);
      Rank(c.ttf, c.ttf_sorted, c.ttf_rank);
    }
    int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
    threads = std::clamp(threads, 1, std::max(1, options.bootstrap));
    struct Tally {
      std::vector<std::uint32_t> front, knee, afront, aknee;
    };
    std::vector<Tally> tallies(threads, Tally{std::vector<std::uint32_t>(nc), std::vector<std::uint32_t>(nc),
                                              std::vector<std::uint32_t>(nc), std::vector<std::uint32_t>(nc)});
    auto work = [&](int t) {
      Tally& tally = tallies[t];
      std::vector<double> bx(nc), by(nc);
      std::vector<std::uint32_t> ci, ct;
      for (int b = t; b < options.bootstrap; b += threads) {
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
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& th : pool) th.join();
    for (int i = 0; i < nc; ++i) {
      std::uint64_t f = 0, k = 0, af = 0, ak = 0;
      for (const Tally& t : tallies) {
        f += t.front[i];
        k += t.knee[i];
        af += t.afront[i];
        ak += t.aknee[i];
      }
      const double n = options.bootstrap;
      rep.points[i].front_rate = f / n;
      rep.points[i].knee_rate = k / n;
      rep.points[i].algorithm_front_rate = af / n;
      rep.points[i].algorithm_knee_rate = ak / n;
    }
  }

  // Step 6: every pair of distributions within (PM, algorithm).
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
          t.median1 = idle ? mx[members[a]] : my[members[a]];
          t.median2 = idle ? mx[members[b]] : my[members[b]];
          t.result = MannWhitneyU(idle ? c1.idle : c1.ttf, idle ? c2.idle : c2.ttf);
          rep.rank_tests.push_back(t);
        }
      }
    }
  }

  // Step 6 within each communication range as well: the paper's own U
  // values fit these groups (docs/STATISTICS.md, "The paper's unit").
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
        rep.range_rank_tests.push_back(t);
      }
    }
  }

  // Step 7.
  std::vector<SuccessRate> rates;
  for (auto& [_, s] : success) rates.push_back(s);
  std::stable_sort(rates.begin(), rates.end(), [](const SuccessRate& a, const SuccessRate& b) {
    if (a.pm != b.pm) return a.pm > b.pm;
    const double ra = RangeKey(a.comm_range), rb = RangeKey(b.comm_range);
    return std::tie(a.algorithm, ra, a.distribution) < std::tie(b.algorithm, rb, b.distribution);
  });
  rep.success = rates;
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
      rep.success_tests.push_back(t);
    }
  }
  return rep;
}

std::vector<ConfigurationPoint> ConfigurationPoints(std::span<const TrialRow> input, AnalysisUnit unit,
                                                    Aggregate aggregate) {
  // Under the configuration unit, the code below runs on one row per
  // configuration: its "median" is that row's value and the extremes are
  // the configurations'; `repeat` says how many trials the row stands for.
  std::vector<TrialRow> aggregated;
  const bool by_config = unit == AnalysisUnit::kConfiguration;
  if (by_config) aggregated = AggregateConfigurations(input, aggregate);
  const std::span<const TrialRow> rows = by_config ? std::span<const TrialRow>(aggregated) : input;
  std::map<std::pair<std::string, int>, GroupRange> ranges;
  for (const TrialRow& r : rows) {
    auto [it, fresh] = ranges.try_emplace({r.map, r.n});
    GroupRange& g = it->second;
    if (fresh) g = {r.map, r.n, 0, 0, r.idleness, r.idleness, r.ttf, r.ttf};
    g.idleness_min = std::min(g.idleness_min, r.idleness);
    g.idleness_max = std::max(g.idleness_max, r.idleness);
    g.ttf_min = std::min(g.ttf_min, r.ttf);
    g.ttf_max = std::max(g.ttf_max, r.ttf);
  }
  // The key orders as the result is sorted: PM true first (hence !pm).
  using Key = std::tuple<bool, std::string, std::string, int, int, double, std::string, std::string>;
  struct Values {
    std::vector<double> idle, ttf;
    int trials = 0;
  };
  std::map<Key, Values> configs;
  for (const TrialRow& r : rows) {
    const GroupRange& g = ranges.at({r.map, r.n});
    Values& v = configs[{!r.pm, r.algorithm, r.map, r.n, r.k, RangeKey(r.comm_range), r.comm_range, r.source}];
    v.idle.push_back(MinMaxNormalise(r.idleness, g.idleness_min, g.idleness_max));
    v.ttf.push_back(MinMaxNormalise(r.ttf, g.ttf_min, g.ttf_max));
    v.trials += by_config ? r.repeat : 1;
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
