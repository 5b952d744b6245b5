// Analyze: the paper's analysis of a trial table (SPEC section 3, steps 1-7;
// the paper's section 3), as plain data for the report writers
// (report/analysis_report.h).
//
//   1. normalise idleness and TTF min-max within each (map, N): 0 best, 1 worst
//   2. label each trial's patroller:searcher distribution from (k, N)
//   3. medians per (algorithm, distribution, PM)
//   4. Pareto front of the medians (both minimised) and its knee, the front
//      point nearest the origin — per PM over all algorithms, and per
//      (PM, algorithm)
//   5. bootstrap: resample every (algorithm, distribution, PM) cell with
//      replacement, recompute 3-4, count how often each point is the knee
//      and how often Pareto-optimal
//   6. Mann-Whitney U + rank-biserial r between distributions within
//      (algorithm, PM), on normalised idleness and on normalised TTF
//   7. search success rate per (algorithm, distribution, PM, comm range) and
//      Fisher's exact test between distributions
//
// Only trials with fixed roles (roles = static) are analysed; the others are
// counted in AnalysisReport::adaptive_trials.
//
// docs/STATISTICS.md states every convention (ties, empty groups, seeds).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/stats.h"
#include "core/trial_table.h"

namespace vigil {

enum class Distribution { kAllPatrol = 0, kPatrolSkew, kHalf, kSearchSkew, kAllSearch };
inline constexpr int kDistributionCount = 5;
const char* DistributionName(Distribution d);  // "All Patrol", ..., "50/50", ...
// Paper Table 2 generalised: k = 0; 0 < k < N/2; k = N/2; N/2 < k < N; k = N.
// For odd N no k is exactly N/2, so there is no 50/50.
Distribution DistributionOf(int k, int n);

// The unit of analysis: what one value in steps 1-7 is. kTrial (the
// default) analyses every trial; kConfiguration first collapses each
// configuration (every parameter but the repeat) into one value per metric,
// the median or mean of its repeats, and then runs every step on those
// values: min-max over the configurations of a (map, N), medians over the
// configurations of a cell, a bootstrap that resamples configurations, and
// Mann-Whitney and Fisher counting configurations. docs/STATISTICS.md says
// which unit the paper's own numbers fit.
enum class AnalysisUnit { kTrial = 0, kConfiguration };
enum class Aggregate { kMedian = 0, kMean };
const char* UnitName(AnalysisUnit u);       // "trial", "configuration"
const char* AggregateName(Aggregate a);     // "median", "mean"

struct AnalysisOptions {
  int bootstrap = 10000;   // resamples; 0 skips step 5
  std::uint64_t seed = 1;  // the bootstrap's seed
  int threads = 0;         // 0: the machine's cores
  AnalysisUnit unit = AnalysisUnit::kTrial;
  Aggregate aggregate = Aggregate::kMedian;  // over repeats; kConfiguration only
};

// The configuration unit's input: one row per configuration (sorted by map,
// n, k, algorithm, comm_range, pm, source), its idleness and TTF the median
// or mean of its repeats' raw values, `found` true when more than half of
// its repeats found the source (for an odd number of repeats the median of
// the 0/1 values; the mean is a rate and Fisher needs a yes or no),
// `repeat` the number of repeats it stands for and `seed` 0.
std::vector<TrialRow> AggregateConfigurations(std::span<const TrialRow> rows, Aggregate aggregate);

struct GroupRange {  // step 1, over the group's units
  std::string map;
  int n = 0;
  int trials = 0;  // trials in the group
  int units = 0;   // values in the group: trials, or configurations
  double idleness_min = 0, idleness_max = 0, ttf_min = 0, ttf_max = 0;
};

struct ParetoPoint {  // steps 3-5, one (algorithm, distribution, PM) cell
  std::string algorithm;
  Distribution distribution;
  bool pm = false;
  int trials = 0;  // trials behind the cell
  int units = 0;   // values in the cell: trials, or configurations
  double median_idleness = 0, median_ttf = 0;  // normalised
  bool on_front = false, knee = false;          // among all algorithms of this PM
  bool on_algorithm_front = false, algorithm_knee = false;  // among this algorithm's points
  double front_rate = 0, knee_rate = 0;          // bootstrap frequencies, 0..1
  double algorithm_front_rate = 0, algorithm_knee_rate = 0;
};

struct RankTest {  // step 6
  std::string metric;  // "idleness" or "ttf" (normalised)
  std::string algorithm;
  bool pm = false;
  std::string comm_range;  // range_rank_tests only; "" when pooled over ranges
  Distribution group1, group2;
  double median1 = 0, median2 = 0;
  MannWhitneyResult result;
};

struct SuccessRate {  // step 7
  std::string algorithm;
  Distribution distribution;
  bool pm = false;
  std::string comm_range;
  int trials = 0;           // trials behind the cell
  int units = 0, found = 0;  // units (trials or configurations), and those that found the source
  double rate() const { return units ? static_cast<double>(found) / units : 0; }
};

struct SuccessTest {  // step 7: group 1 = (found, not found) of group1
  std::string algorithm;
  bool pm = false;
  std::string comm_range;
  Distribution group1, group2;
  FisherResult result;
};

struct AnalysisReport {
  int trials = 0;  // trials analysed: those under roles = static
  // Trials under another role policy, left out of every step: k is their
  // initial split, not a distribution (report/adaptive_study.h analyses
  // them beside the static ones).
  int adaptive_trials = 0;
  AnalysisUnit unit = AnalysisUnit::kTrial;
  Aggregate aggregate = Aggregate::kMedian;
  int units = 0;  // values analysed: == trials, or the number of configurations
  int bootstrap = 0;
  std::uint64_t seed = 0;
  std::vector<GroupRange> groups;
  std::vector<ParetoPoint> points;  // sorted: pm (true first), algorithm, distribution
  std::vector<RankTest> rank_tests;
  // The same tests within each (PM, algorithm, communication range), sorted
  // by PM (true first), algorithm, range (numeric, global last), group 1.
  std::vector<RankTest> range_rank_tests;
  std::vector<SuccessRate> success;
  std::vector<SuccessTest> success_tests;
};

AnalysisReport Analyze(std::span<const TrialRow> rows, const AnalysisOptions& options = {});

// Every configuration — all parameters but the repeat — with the medians of
// its trials' idleness and TTF, normalised as step 1 normalises them (within
// the configuration's (map, N) over all `rows`). For plots of every
// configuration beside the distribution medians. Sorted by (pm true first,
// algorithm, map, n, k, comm_range, source).
struct ConfigurationPoint {
  bool pm = false;
  std::string algorithm;
  Distribution distribution = Distribution::kAllPatrol;
  std::string map;
  int n = 0, k = 0;
  std::string comm_range, source;
  int trials = 0;
  double median_idleness = 0, median_ttf = 0;  // normalised
};
// Under AnalysisUnit::kConfiguration the values are those the analysis uses
// then: each configuration's median or mean of its raw repeats, min-max
// normalised over the configurations of its (map, N).
std::vector<ConfigurationPoint> ConfigurationPoints(std::span<const TrialRow> rows,
                                                    AnalysisUnit unit = AnalysisUnit::kTrial,
                                                    Aggregate aggregate = Aggregate::kMedian);

// Step 4 on its own, for any points: flags of the non-dominated points (a
// duplicate of a front point is on the front too) and the index of the knee
// (the lowest index among equally near points); -1 for no points.
struct Front {
  std::vector<bool> on_front;
  int knee = -1;
};
Front ParetoFront(std::span<const double> x, std::span<const double> y);

// Step 1 on its own: (v - min) / (max - min); all 0 when max == min.
double MinMaxNormalise(double v, double min, double max);

}  // namespace vigil
