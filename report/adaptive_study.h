// AdaptiveStudy: do role policies that adapt to what the robots sense beat
// every static patroller:searcher split? The paper's Pareto analysis
// (core/analysis.h), extended to a table whose trials carry a role policy
// (`roles`, `role_config`; k is the initial split).
//
// Every trial is normalised as the paper normalises it: idleness and TTF
// min-max within its (map, N), over all the table's trials, static and
// adaptive alike, so every point is on one scale. A point is the medians of
// one (PM, algorithm, roles, role_config, initial distribution) cell, the
// distribution being the paper's label of (k, N); the static points are the
// paper's (algorithm, distribution) points, and their front and knee per PM
// are the paper's. For each adaptive point, against its PM's static knee:
//
//   dominance_rate  the bootstrap share of resamples in which the point's
//                   medians are <= the knee's on both objectives and < on
//                   one (every cell resampled with replacement, the knee
//                   being the observed knee's cell)
//   front_rate      the share in which no static point dominates it: it
//                   lies on or beyond the static front
//   idleness_test,  Mann-Whitney U on the normalised values, the point's
//   ttf_test        trials first: rank-biserial r < 0 when it is lower
//
// Per (policy, PM) the best point (the highest dominance rate, then the
// nearest the origin) is set against the knee in each (map, N) and each
// communication range, and counted over the (map, N, range) groups where
// its medians dominate the knee's. Success rates by range as the paper's
// figure 3 has them, PSO's per static distribution, beside each policy's
// most successful PSO point. BuildAdaptiveStudyPage
// renders the study as one self-contained HTML page (inline SVG, a Pareto
// plot per PM); AdaptiveStudyJson as JSON. Both are pure functions of the
// study, and the study of its rows and options.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/analysis.h"
#include "core/stats.h"
#include "core/trial_table.h"

namespace vigil {

struct AdaptivePoint {
  bool pm = false;
  std::string algorithm;
  std::string roles = "static";
  std::string role_config;  // "" for static
  Distribution distribution = Distribution::kAllPatrol;  // of the initial split
  int trials = 0;
  double median_idleness = 0, median_ttf = 0;  // normalised
  double success = 0;                          // share of trials that found the source
  double mean_switches = 0;                    // role changes per trial
  // Static points: on their PM's static front, and its knee.
  bool on_static_front = false, static_knee = false;
  // Adaptive points, against their PM's static knee (observed medians and
  // the bootstrap's rates; the rates are NaN without a bootstrap).
  bool dominates_knee = false, beyond_front = false;
  double dominance_rate = 0, front_rate = 0;
  MannWhitneyResult idleness_test, ttf_test;
  // AdaptivePointName with only the policy's parameters that differ
  // between its configurations in the study: what the page shows.
  std::string label;
  bool is_static() const { return roles == "static"; }
};

// The best point of a policy within one slice of the trials, against the
// static knee's trials in the same slice.
struct AdaptiveSlice {
  bool pm = false;
  std::string roles;
  int point = -1;          // index into AdaptiveStudy::points
  std::string map;         // a (map, N) slice; "" for a range slice
  int n = 0;
  std::string comm_range;  // a range slice; "" for a (map, N) slice
  int trials = 0, knee_trials = 0;
  double median_idleness = 0, median_ttf = 0, knee_idleness = 0, knee_ttf = 0;
  double success = 0, knee_success = 0;
  MannWhitneyResult idleness_test, ttf_test;
};

struct AdaptiveBest {  // per (policy, PM)
  bool pm = false;
  std::string roles;
  int point = -1;  // its best point
  int knee = -1;   // the PM's static knee
  // The (map, N, range) groups both have trials in, and those where the
  // best point's medians dominate the knee's.
  int groups = 0, groups_dominated = 0;
};

struct AdaptiveSuccess {  // the paper's figure 3: success by range
  bool pm = false;
  int point = -1;  // a static PSO point or a policy's most successful PSO point
  std::string comm_range;
  int trials = 0, found = 0;
  double rate() const { return trials ? static_cast<double>(found) / trials : 0; }
};

struct AdaptiveStudyOptions {
  int bootstrap = 1000;  // 0: no rates (NaN)
  std::uint64_t seed = 1;
  int threads = 0;       // 0: the machine's cores
  std::string source;    // what the table is, for the page's header
};

struct AdaptiveStudy {
  std::string source;
  int trials = 0;
  int bootstrap = 0;
  std::vector<std::string> policies;  // the adaptive ones, registry order, then any other name
  std::vector<AdaptivePoint> points;  // PM true first; static first, then policies; config, algorithm, distribution
  std::vector<AdaptiveBest> best;     // PM true first, policy order
  std::vector<AdaptiveSlice> slices;  // per best: (map, N) slices, then ranges in numeric order
  std::vector<AdaptiveSuccess> success;  // PM true first; static, then policies; ranges in order
};

// True when the rows hold static trials and trials of at least one other
// role policy: `vigil report` then writes the study.
bool HasAdaptiveStudy(std::span<const TrialRow> rows);

AdaptiveStudy StudyAdaptive(std::span<const TrialRow> rows, const AdaptiveStudyOptions& options);

// The bootstrap's step on its own. A sample is one cell's normalised
// (idleness, TTF) pairs, resampled as pairs. For each candidate: the share
// of `bootstrap` resamples in which its medians dominate those of
// statics[knee], and the share in which no static sample's medians
// dominate its own. Resample b draws from DeriveSeed(seed, b), cells in
// order (statics, then candidates), so the rates do not depend on threads.
struct PairSample {
  std::vector<double> idleness, ttf;
};
struct DominanceRates {
  std::vector<double> dominance, front;
};
DominanceRates BootstrapDominance(std::span<const PairSample> statics, int knee,
                                  std::span<const PairSample> candidates, int bootstrap, std::uint64_t seed,
                                  int threads);

// "give-up give_up_after=300, HC-PSO from Search Skew"; "HC-PSO Search Skew"
// for a static point.
std::string AdaptivePointName(const AdaptivePoint& p);

std::string BuildAdaptiveStudyPage(const AdaptiveStudy& study);
std::string AdaptiveStudyJson(const AdaptiveStudy& study);

}  // namespace vigil
