// The hand-built trial tables the analysis is tested on, shared by
// core/analysis_test.cc (what Analyze computes from them) and
// report/analysis_report_test.cc (how the writers print it). Each table's
// comment works its expected analysis out by hand.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/analysis.h"
#include "core/trial_table.h"

namespace vigil {

// One trial of (map, n, k, algorithm, pm) at source "open", repeat 0.
inline TrialRow Row(const std::string& map, int n, int k, const std::string& algorithm, bool pm, double idleness,
                    double ttf, bool found = false, const std::string& range = "2.5") {
  TrialRow r;
  r.map = map;
  r.n = n;
  r.k = k;
  r.algorithm = algorithm;
  r.pm = pm;
  r.idleness = idleness;
  r.ttf = ttf;
  r.found = found;
  r.comm_range = range;
  r.source = "open";
  return r;
}

// Two (map, N) groups with different scales:
//   group a/6:  idleness 10..20,   TTF 100..300: norm = ((i-10)/10, (t-100)/200)
//   group b/12: idleness 100..300, TTF 0..1000:  norm = ((i-100)/200, t/1000)
// Rows, with their normalised (idleness, TTF):
//   PM true, pso
//     All Patrol   r1 a k0 (0, 1)      r2 b k0 (0.1, 0.9)   r3 a k0 (0.2, 0.7)
//                  medians (0.1, 0.9)
//     Patrol Skew  r4 a k1 (0.25, 0.5) r5 b k3 (0.25, 0.25) r6 b k5 (0.5, 0.25)
//                  r7 a k2 (0, 0)      medians (0.25, 0.25)
//     All Search   r8 a k6 (1, 0)      r9 b k12 (0.8, 0.1)  r10 b k12 (0.9, 0.2)
//                  medians (0.9, 0.1)
//   PM true, ecoli
//     50/50        r11 a k3 (0.5, 0.5) r12 b k6 (0.5, 0.5)  medians (0.5, 0.5)
//     All Search   r13 a k6 (0.75, 0)  r14 b k12 (0.75, 0)  medians (0.75, 0)
//   PM false, pso
//     All Patrol   r15 b k0 (0, 1)
//     All Search   r16 b k12 (1, 0)
// Front of PM true over all algorithms: pso All Patrol (0.1, 0.9), pso Patrol
// Skew (0.25, 0.25) and ecoli All Search (0.75, 0); ecoli 50/50 is dominated
// by pso Patrol Skew, pso All Search (0.9, 0.1) by ecoli All Search. Knee:
// pso Patrol Skew, |.| = 0.354.
// Per algorithm: pso's front is all three of its points (knee Patrol Skew);
// ecoli's is both (knee 50/50: 0.707 < 0.75).
// PM false: both points on the front, equally near (1): the knee is the
// lower index, All Patrol.
// Normalised over all trials instead (idleness 10..300, TTF 0..1000) the
// medians would be entirely different, e.g. r7 would be (0, 0.1).
inline std::vector<TrialRow> HandRows() {
  return {
      Row("a", 6, 0, "pso", true, 10, 300, true, "2.5"),      // r1
      Row("b", 12, 0, "pso", true, 120, 900, false, "2.5"),   // r2
      Row("a", 6, 0, "pso", true, 12, 240, true, "global"),   // r3
      Row("a", 6, 1, "pso", true, 12.5, 200, true, "2.5"),    // r4
      Row("b", 12, 3, "pso", true, 150, 250, true, "2.5"),    // r5
      Row("b", 12, 5, "pso", true, 200, 250, true, "global"), // r6
      Row("a", 6, 2, "pso", true, 10, 100, false, "2.5"),     // r7
      Row("a", 6, 6, "pso", true, 20, 100, false, "2.5"),     // r8
      Row("b", 12, 12, "pso", true, 260, 100, false, "2.5"),  // r9
      Row("b", 12, 12, "pso", true, 280, 200, true, "global"),// r10
      Row("a", 6, 3, "ecoli", true, 15, 200, true, "2.5"),    // r11
      Row("b", 12, 6, "ecoli", true, 200, 500, true, "2.5"),  // r12
      Row("a", 6, 6, "ecoli", true, 17.5, 100, false, "2.5"), // r13
      Row("b", 12, 12, "ecoli", true, 250, 0, true, "2.5"),   // r14
      Row("b", 12, 0, "pso", false, 100, 1000, false, "2.5"), // r15
      Row("b", 12, 12, "pso", false, 300, 0, true, "2.5"),    // r16
  };
}

inline AnalysisReport HandReport(int bootstrap = 0, std::uint64_t seed = 1, int threads = 1) {
  const std::vector<TrialRow> rows = HandRows();
  AnalysisOptions o;
  o.bootstrap = bootstrap;
  o.seed = seed;
  o.threads = threads;
  return Analyze(rows, o);
}

// One (map, N) = (a, 6), pso, PM true, 2.5 m, source open; three repeats of
// four configurations, plus a fifth trial of k = 0 at another source:
//   C0 k0 open   idleness {10, 30, 11}  TTF {500, 500, 400}  found 0 of 3
//   C1 k1        idleness {12, 14, 40}  TTF {100, 300, 200}  found 2 of 3
//   C2 k2        idleness {13, 13, 16}  TTF {100, 100, 400}  found 3 of 3
//   C6 k6        idleness {20, 20, 20}  TTF {0, 60, 30}      found 1 of 3
//   C0' k0 west  idleness {11}          TTF {450}            found 0 of 1
// Medians: C0 (11, 500), C1 (14, 200), C2 (13, 100), C6 (20, 30), C0' (11, 450).
// Means:   C0 (17, 466.67), C1 (22, 200), C2 (14, 200), C6 (20, 30), C0' (11, 450).
inline std::vector<TrialRow> RepeatRows() {
  std::vector<TrialRow> rows;
  auto add = [&rows](int k, const std::string& source, std::vector<double> idle, std::vector<double> ttf,
                     std::vector<bool> found) {
    for (std::size_t i = 0; i < idle.size(); ++i) {
      TrialRow r = Row("a", 6, k, "pso", true, idle[i], ttf[i], found[i], "2.5");
      r.source = source;
      r.repeat = static_cast<int>(i);
      r.seed = 100 + i;
      rows.push_back(r);
    }
  };
  // Interleaved on purpose: aggregation must not depend on the row order.
  add(6, "open", {20, 20, 20}, {0, 60, 30}, {true, false, false});
  add(1, "open", {12, 14, 40}, {100, 300, 200}, {true, true, false});
  add(0, "west", {11}, {450}, {false});
  add(0, "open", {10, 30, 11}, {500, 500, 400}, {false, false, false});
  add(2, "open", {13, 13, 16}, {100, 100, 400}, {true, true, true});
  return rows;
}

inline AnalysisReport RepeatReport(Aggregate a, int bootstrap = 0) {
  const std::vector<TrialRow> rows = RepeatRows();
  AnalysisOptions o;
  o.unit = AnalysisUnit::kConfiguration;
  o.aggregate = a;
  o.bootstrap = bootstrap;
  o.threads = 1;
  return Analyze(rows, o);
}

}  // namespace vigil
