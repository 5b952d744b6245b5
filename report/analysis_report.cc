// The analysis report in three forms: a terminal table for people, JSON for
// programs, CSV for pandas. All three come from the same AnalysisReport, so
// they cannot disagree. The table shows the Pareto analysis in full and, of
// the tests, those between neighbouring distributions; JSON and CSV hold
// every test.
#include "report/analysis_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/printable.h"

namespace vigil {
namespace {

std::string F(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string Pct(double v) { return F("%5.1f%%", 100 * v); }

std::string P(double p) { return p < 0.001 ? "<0.001" : F("%.3f", p); }

const char* PmName(bool pm) { return pm ? "true" : "false"; }

// A name from the trial table (a map, an algorithm, a range) as the table
// and the CSV print it: the table may come from elsewhere, and an ESC or an
// OSC sequence in it must reach the terminal as text (core/printable.h).
std::string T(const std::string& s) { return TerminalSafe(s); }

// Dumped JSON with the control characters the dump leaves as they are
// (DEL, C1, the bidi controls: core/printable.h) written as \uXXXX escapes.
// They can only be inside strings, where the escape means the same
// character; the C0 ones are escaped by the dump already, or are its layout.
std::string JsonTerminalSafe(const std::string& dumped) {
  std::string out;
  out.reserve(dumped.size());
  for (std::size_t i = 0; i < dumped.size();) {
    const auto [cp, n] = printable_detail::Decode(dumped, i);
    if (n > 0 && cp >= 0x7F && printable_detail::IsControl(cp)) {
      // Past U+FFFF (the format characters of plane 14) JSON spells a
      // character as its UTF-16 surrogate pair.
      const unsigned c = static_cast<unsigned>(cp);
      char buf[16];
      if (c > 0xFFFF) {
        std::snprintf(buf, sizeof buf, "\\u%04x\\u%04x", 0xD800u + (((c - 0x10000u) >> 10) & 0x3FFu),
                      0xDC00u + ((c - 0x10000u) & 0x3FFu));
      } else {
        std::snprintf(buf, sizeof buf, "\\u%04x", c & 0xFFFFu);
      }
      out += buf;
    } else {
      out.append(dumped, i, std::max<std::size_t>(n, 1));
    }
    i += std::max<std::size_t>(n, 1);
  }
  return out;
}

// The same as one CSV field, quoted when it holds a comma or a quote.
std::string C(const std::string& s) {
  std::string t = T(s);
  if (t.find_first_of(",\"") == std::string::npos) return t;
  std::string q = "\"";
  for (char c : t) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

bool Adjacent(Distribution a, Distribution b) {
  return std::abs(static_cast<int>(a) - static_cast<int>(b)) == 1;
}

// JSON number or null for non-finite values (an odds ratio can be inf/NaN).
nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// A communication range as JSON: metres as a number, "global" as that
// text (the trial table's two spellings). Text that is neither (a table
// the reader accepted cannot hold one) stays text rather than be lost.
nlohmann::json RangeJson(const std::string& range) {
  if (range == "global") return range;
  char* end = nullptr;
  const double metres = std::strtod(range.c_str(), &end);
  if (range.empty() || end != range.c_str() + range.size() || !std::isfinite(metres)) return range;
  return metres;
}

}  // namespace

std::string ReportTable(const AnalysisReport& r) {
  std::string out;
  char line[512];
  const bool by_config = r.unit == AnalysisUnit::kConfiguration;
  std::snprintf(line, sizeof line, "vigil analysis: %d trials in %zu (map, N) groups; bootstrap %d resamples (seed %llu)\n",
                r.trials, r.groups.size(), r.bootstrap, static_cast<unsigned long long>(r.seed));
  out += line;
  if (r.adaptive_trials > 0) {
    std::snprintf(line, sizeof line,
                  "left out: %d trials under a role policy other than static (k is their initial split, not a "
                  "distribution); vigil report sets them beside the static ones\n",
                  r.adaptive_trials);
    out += line;
  }
  if (by_config) {
    std::snprintf(line, sizeof line,
                  "unit: configuration — %d configurations, each the %s of its repeats; every count below "
                  "counts configurations\n",
                  r.units, AggregateName(r.aggregate));
    out += line;
  }
  for (const GroupRange& g : r.groups) {
    std::snprintf(line, sizeof line, "  %-12s N=%-3d %6d trials  idleness %.2f..%.2f  ttf %.0f..%.0f\n",
                  T(g.map).c_str(), g.n, g.trials, g.idleness_min, g.idleness_max, g.ttf_min, g.ttf_max);
    out += line;
    if (by_config) {
      out.pop_back();
      std::snprintf(line, sizeof line, "  (%d configurations)\n", g.units);
      out += line;
    }
  }
  for (bool pm : {true, false}) {
    bool any = false;
    for (const ParetoPoint& p : r.points) any |= p.pm == pm;
    if (!any) continue;
    out += "\nPM = " + std::string(PmName(pm)) +
           ": medians of normalised idleness and TTF (0 best), Pareto front over all algorithms\n";
    std::snprintf(line, sizeof line, "  %-8s %-12s %7s %8s %8s %6s %5s %9s %8s\n", "algo", "distribution",
                  by_config ? "configs" : "trials",
                  "idleness", "ttf", "front", "knee", "P(front)", "P(knee)");
    out += line;
    for (const ParetoPoint& p : r.points) {
      if (p.pm != pm) continue;
      std::snprintf(line, sizeof line, "  %-8s %-12s %7d %8.3f %8.3f %6s %5s %9s %8s\n", T(p.algorithm).c_str(),
                    DistributionName(p.distribution), p.units, p.median_idleness, p.median_ttf,
                    p.on_front ? "yes" : "", p.knee ? "KNEE" : "", Pct(p.front_rate).c_str(),
                    Pct(p.knee_rate).c_str());
      out += line;
    }
    out += "  knee per algorithm:";
    for (const ParetoPoint& p : r.points) {
      if (p.pm == pm && p.algorithm_knee) {
        out += ' ';
        out += T(p.algorithm) + " " + DistributionName(p.distribution) + " (" + Pct(p.algorithm_knee_rate) +
               " of resamples, on its front in " + Pct(p.algorithm_front_rate) + ");";
      }
    }
    out += "\n";
  }

  // Success rate by communication range.
  std::set<std::string> ranges_seen;
  std::vector<std::string> ranges;
  for (const SuccessRate& s : r.success) {
    if (ranges_seen.insert(s.comm_range).second) ranges.push_back(s.comm_range);
  }
  std::sort(ranges.begin(), ranges.end(), [](const std::string& a, const std::string& b) {
    auto key = [](const std::string& x) { return x == "global" ? INFINITY : std::strtod(x.c_str(), nullptr); };
    return key(a) < key(b);
  });
  for (bool pm : {true, false}) {
    std::map<std::pair<std::string, int>, std::map<std::string, const SuccessRate*>> grid;
    for (const SuccessRate& s : r.success) {
      if (s.pm == pm) grid[{s.algorithm, static_cast<int>(s.distribution)}][s.comm_range] = &s;
    }
    if (grid.empty()) continue;
    out += "\nPM = " + std::string(PmName(pm)) + ": search success rate by communication range\n";
    std::snprintf(line, sizeof line, "  %-8s %-12s", "algo", "distribution");
    out += line;
    for (const auto& c : ranges) {
      std::snprintf(line, sizeof line, " %8s", T(c == "global" ? c : c + " m").c_str());
      out += line;
    }
    out += "\n";
    for (const auto& [key, row] : grid) {
      std::snprintf(line, sizeof line, "  %-8s %-12s", T(key.first).c_str(), DistributionName(static_cast<Distribution>(key.second)));
      out += line;
      for (const auto& c : ranges) {
        auto it = row.find(c);
        std::snprintf(line, sizeof line, " %8s", it == row.end() ? "-" : Pct(it->second->rate()).c_str());
        out += line;
      }
      out += "\n";
    }
  }

  out += "\nMann-Whitney U between neighbouring distributions (two-sided; U = U1 of group 1; r > 0: group 1 larger)\n";
  std::snprintf(line, sizeof line, "  %-5s %-8s %-8s %-12s %-12s %6s %6s %11s %8s %7s\n", "PM", "algo", "metric", "group 1",
                "group 2", "n1", "n2", "U", "p", "r");
  out += line;
  for (const RankTest& t : r.rank_tests) {
    if (!Adjacent(t.group1, t.group2)) continue;
    std::snprintf(line, sizeof line, "  %-5s %-8s %-8s %-12s %-12s %6d %6d %11.1f %8s %7.3f\n", PmName(t.pm),
                  T(t.algorithm).c_str(), T(t.metric).c_str(), DistributionName(t.group1), DistributionName(t.group2),
                  t.result.n1, t.result.n2, t.result.u1, P(t.result.p).c_str(), t.result.rank_biserial);
    out += line;
  }
  out += "\nFisher's exact test of search success between neighbouring distributions (two-sided)\n";
  std::snprintf(line, sizeof line, "  %-5s %-8s %-7s %-12s %-12s %6s %6s %9s %8s\n", "PM", "algo", "range", "group 1",
                "group 2", "n1", "n2", "OR", "p");
  out += line;
  for (const SuccessTest& t : r.success_tests) {
    if (!Adjacent(t.group1, t.group2)) continue;
    const FisherResult& f = t.result;
    std::snprintf(line, sizeof line, "  %-5s %-8s %-7s %-12s %-12s %6lld %6lld %9s %8s\n", PmName(t.pm),
                  T(t.algorithm).c_str(), T(t.comm_range).c_str(), DistributionName(t.group1), DistributionName(t.group2),
                  static_cast<long long>(f.a + f.b), static_cast<long long>(f.c + f.d),
                  std::isfinite(f.odds_ratio) ? F("%.2f", f.odds_ratio).c_str() : (std::isnan(f.odds_ratio) ? "nan" : "inf"),
                  P(f.p).c_str());
    out += line;
  }
  out += "\n(every pair of distributions is in --format json and csv)\n";
  return out;
}

std::string ReportJson(const AnalysisReport& r) {
  nlohmann::json j;
  j["trials"] = r.trials;
  if (r.adaptive_trials > 0) j["adaptive_trials_left_out"] = r.adaptive_trials;
  j["unit"] = UnitName(r.unit);
  j["units"] = r.units;  // values analysed: trials, or configurations
  if (r.unit == AnalysisUnit::kConfiguration) j["aggregate"] = AggregateName(r.aggregate);
  j["bootstrap"] = {{"resamples", r.bootstrap}, {"seed", r.seed}};
  for (const GroupRange& g : r.groups) {
    j["groups"].push_back({{"map", g.map}, {"n", g.n}, {"trials", g.trials}, {"units", g.units},
                           {"idleness_min", g.idleness_min}, {"idleness_max", g.idleness_max},
                           {"ttf_min", g.ttf_min}, {"ttf_max", g.ttf_max}});
  }
  for (const ParetoPoint& p : r.points) {
    j["points"].push_back({{"pm", p.pm}, {"algorithm", p.algorithm}, {"distribution", DistributionName(p.distribution)},
                           {"trials", p.trials}, {"units", p.units}, {"median_idleness", p.median_idleness}, {"median_ttf", p.median_ttf},
                           {"pareto", p.on_front}, {"knee", p.knee}, {"pareto_rate", p.front_rate},
                           {"knee_rate", p.knee_rate}, {"algorithm_pareto", p.on_algorithm_front},
                           {"algorithm_knee", p.algorithm_knee}, {"algorithm_pareto_rate", p.algorithm_front_rate},
                           {"algorithm_knee_rate", p.algorithm_knee_rate}});
  }
  for (const RankTest& t : r.rank_tests) {
    j["mann_whitney"].push_back({{"pm", t.pm}, {"algorithm", t.algorithm}, {"metric", t.metric},
                                 {"group1", DistributionName(t.group1)}, {"group2", DistributionName(t.group2)},
                                 {"n1", t.result.n1}, {"n2", t.result.n2}, {"u", t.result.u1}, {"z", t.result.z},
                                 {"p", t.result.p}, {"exact", t.result.exact}, {"rank_biserial", t.result.rank_biserial},
                                 {"median1", t.median1}, {"median2", t.median2}});
  }
  for (const RankTest& t : r.range_rank_tests) {
    j["mann_whitney_by_range"].push_back(
        {{"pm", t.pm}, {"algorithm", t.algorithm}, {"comm_range", RangeJson(t.comm_range)}, {"metric", t.metric},
         {"group1", DistributionName(t.group1)}, {"group2", DistributionName(t.group2)}, {"n1", t.result.n1},
         {"n2", t.result.n2}, {"u", t.result.u1}, {"z", t.result.z}, {"p", t.result.p}, {"exact", t.result.exact},
         {"rank_biserial", t.result.rank_biserial}, {"median1", t.median1}, {"median2", t.median2}});
  }
  for (const SuccessRate& s : r.success) {
    j["success"].push_back({{"pm", s.pm}, {"algorithm", s.algorithm}, {"distribution", DistributionName(s.distribution)},
                            {"comm_range", RangeJson(s.comm_range)}, {"trials", s.trials}, {"units", s.units}, {"found", s.found}, {"rate", s.rate()}});
  }
  for (const SuccessTest& t : r.success_tests) {
    const FisherResult& f = t.result;
    j["fisher"].push_back({{"pm", t.pm}, {"algorithm", t.algorithm}, {"comm_range", RangeJson(t.comm_range)},
                           {"group1", DistributionName(t.group1)}, {"group2", DistributionName(t.group2)},
                           {"n1", f.a + f.b}, {"n2", f.c + f.d}, {"found1", f.a}, {"found2", f.c},
                           {"odds_ratio", Num(f.odds_ratio)}, {"p", f.p}});
  }
  for (const char* key : {"groups", "points", "mann_whitney", "mann_whitney_by_range", "success", "fisher"}) {
    if (!j.contains(key)) j[key] = nlohmann::json::array();
  }
  // Bytes that are not UTF-8 (a table from elsewhere) become U+FFFD.
  return JsonTerminalSafe(j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace)) + "\n";
}

std::string ReportCsv(const AnalysisReport& r) {
  // One long table; `section` says which columns a row uses.
  std::string out =
      "section,pm,algorithm,distribution,comm_range,metric,group1,group2,n1,n2,statistic,p,effect_size,"
      "median_idleness,median_ttf,pareto,knee,pareto_rate,knee_rate,algorithm_pareto,algorithm_knee,"
      "algorithm_pareto_rate,algorithm_knee_rate,trials,found,rate,unit,units\n";
  // unit: what n1, n2, found and units count (trials or configurations).
  const std::string unit = UnitName(r.unit);
  auto num = [](double v) { return std::isfinite(v) ? F("%.10g", v) : std::string(std::isnan(v) ? "nan" : "inf"); };
  auto b = [](bool v) { return std::string(v ? "true" : "false"); };
  for (const ParetoPoint& p : r.points) {
    out += "pareto," + b(p.pm) + "," + C(p.algorithm) + "," + DistributionName(p.distribution) + ",,,,,,,,,," +
           num(p.median_idleness) + "," + num(p.median_ttf) + "," + b(p.on_front) + "," + b(p.knee) + "," +
           num(p.front_rate) + "," + num(p.knee_rate) + "," + b(p.on_algorithm_front) + "," + b(p.algorithm_knee) +
           "," + num(p.algorithm_front_rate) + "," + num(p.algorithm_knee_rate) + "," + std::to_string(p.trials) +
           ",,," + unit + "," + std::to_string(p.units) + "\n";
  }
  for (const RankTest& t : r.rank_tests) {
    out += "mann_whitney," + b(t.pm) + "," + C(t.algorithm) + ",,," + C(t.metric) + "," + DistributionName(t.group1) + "," +
           DistributionName(t.group2) + "," + std::to_string(t.result.n1) + "," + std::to_string(t.result.n2) + "," +
           num(t.result.u1) + "," + num(t.result.p) + "," + num(t.result.rank_biserial) + ",,,,,,,,,,,,,," + unit + ",\n";
  }
  for (const RankTest& t : r.range_rank_tests) {
    out += "mann_whitney_by_range," + b(t.pm) + "," + C(t.algorithm) + ",," + C(t.comm_range) + "," + C(t.metric) + "," +
           DistributionName(t.group1) + "," + DistributionName(t.group2) + "," + std::to_string(t.result.n1) + "," +
           std::to_string(t.result.n2) + "," + num(t.result.u1) + "," + num(t.result.p) + "," +
           num(t.result.rank_biserial) + ",,,,,,,,,,,,,," + unit + ",\n";
  }
  for (const SuccessRate& s : r.success) {
    out += "success," + b(s.pm) + "," + C(s.algorithm) + "," + DistributionName(s.distribution) + "," + C(s.comm_range) +
           ",,,,,,,,,,,,,,,,,,," + std::to_string(s.trials) + "," + std::to_string(s.found) + "," + num(s.rate()) + "," + unit + "," +
           std::to_string(s.units) + "\n";
  }
  for (const SuccessTest& t : r.success_tests) {
    const FisherResult& f = t.result;
    out += "fisher," + b(t.pm) + "," + C(t.algorithm) + ",," + C(t.comm_range) + ",found," + DistributionName(t.group1) +
           "," + DistributionName(t.group2) + "," + std::to_string(f.a + f.b) + "," + std::to_string(f.c + f.d) + "," +
           num(f.odds_ratio) + "," + num(f.p) + "," + num(f.odds_ratio) + ",,,,,,,,,,,,,," + unit + ",\n";
  }
  return out;
}

}  // namespace vigil
