// The reproduction report's page. Everything the page shows comes from three
// Analyze runs (one per unit) and, for the figures the analysis does not
// make (success by range for the paper's two groups, medians by k, the
// idleness extremes), from the rows directly or from Analyze of a subset.
// The page is written for a reader who has the paper open: each figure says
// what the paper's figure shows and where vigil's differs in how it is
// drawn; each table row quotes the paper's sentence.
#include "report/reproduction_report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/stats.h"
#include "report/svg_chart.h"

namespace vigil {
namespace {

std::string F(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}
std::string Pct(double v) { return F("%.1f%%", 100 * v); }
std::string H(const std::string& s) { return XmlEscape(s); }

std::string AlgorithmLabel(const std::string& a) {
  if (a == "hcpso") return "HC-PSO";
  if (a == "pso") return "PSO";
  if (a == "ecoli") return "ECOLI";
  return a;
}
std::string RangeLabel(const std::string& r) { return r == "global" ? "global" : r + " m"; }
double RangeKey(const std::string& r) { return r == "global" ? INFINITY : std::strtod(r.c_str(), nullptr); }

const char* kPalette[] = {"#1f77b4", "#d95f02", "#1b9e77", "#7570b3", "#e7298a", "#66a61e", "#a6761d"};
const char* kDistColor[] = {"#888888", "#1f77b4", "#9467bd", "#2ca02c", "#d62728"};
constexpr Marker kDistMarker[] = {Marker::kCircle, Marker::kSquare, Marker::kDiamond, Marker::kTriangleUp,
                                  Marker::kTriangleDown};
constexpr const char* kKneeColor = "#e00000";

struct UnitRun {
  std::string key, label;
  AnalysisReport report;
};

std::vector<std::string> Algorithms(const AnalysisReport& r) {
  std::set<std::string> s;
  for (const ParetoPoint& p : r.points) s.insert(p.algorithm);
  return {s.begin(), s.end()};
}

std::string AlgorithmColor(const std::vector<std::string>& algs, const std::string& a) {
  const auto it = std::find(algs.begin(), algs.end(), a);
  return kPalette[(it - algs.begin()) % 7];
}

std::string PointName(const ParetoPoint& p) { return AlgorithmLabel(p.algorithm) + " " + DistributionName(p.distribution); }

// Figure 1: one PM's distribution medians, front and knee.
std::string ParetoFigure(const AnalysisReport& r, bool pm) {
  const std::vector<std::string> algs = Algorithms(r);
  std::vector<const ParetoPoint*> pts;
  for (const ParetoPoint& p : r.points) {
    if (p.pm == pm) pts.push_back(&p);
  }
  if (pts.empty()) return "<p>No trials with PM = " + std::string(pm ? "true" : "false") + ".</p>\n";
  // The paper crops its axis to leave out All Patrol (TTF near 1): do the
  // same when there is something else to show, and say where they are.
  double x_max = 0, y_max = 0, ap_lo = INFINITY, ap_hi = -INFINITY;
  bool others = false;
  for (const ParetoPoint* p : pts) {
    if (p->distribution == Distribution::kAllPatrol) {
      ap_lo = std::min(ap_lo, p->median_ttf);
      ap_hi = std::max(ap_hi, p->median_ttf);
    } else {
      others = true;
    }
  }
  for (const ParetoPoint* p : pts) {
    if (others && p->distribution == Distribution::kAllPatrol) continue;
    x_max = std::max(x_max, p->median_ttf);
    y_max = std::max(y_max, p->median_idleness);
  }
  // Room above the highest point for the knee's note, and a little below 0
  // so that points on an axis are not cut in half.
  const double xr = x_max > 0 ? x_max * 1.12 : 1, yr = y_max > 0 ? y_max * 1.3 : 1;
  SvgChart c(std::string("pareto-pm-") + (pm ? "true" : "false"), 590, 420,
             std::string("PM = ") + (pm ? "true" : "false") + ": distribution medians, Pareto front and knee");
  c.SetX(-0.025 * xr, xr, "median normalised TTF (0 = best)", NiceTicks(0, xr));
  c.SetY(-0.03 * yr, yr, "median normalised idleness (0 = best)", NiceTicks(0, yr));
  std::vector<const ParetoPoint*> front;
  for (const ParetoPoint* p : pts) {
    if (p->on_front) front.push_back(p);
  }
  std::sort(front.begin(), front.end(), [](auto a, auto b) { return a->median_ttf < b->median_ttf; });
  std::vector<double> fx, fy;
  for (const ParetoPoint* p : front) {
    fx.push_back(p->median_ttf);
    fy.push_back(p->median_idleness);
  }
  c.AddLine(fx, fy, "#555", true, 1.5);
  const ParetoPoint* knee = nullptr;
  for (const ParetoPoint* p : pts) {
    std::string tip = PointName(*p) + ": TTF " + F("%.3f", p->median_ttf) + ", idleness " + F("%.4f", p->median_idleness);
    if (r.bootstrap > 0) tip += ", P(front) " + Pct(p->front_rate) + ", P(knee) " + Pct(p->knee_rate);
    std::string attrs = "data-point=\"" + H(p->algorithm + "|" + DistributionName(p->distribution)) + "\"";
    if (p->knee) {
      attrs += " data-knee=\"" + H(p->algorithm + "|" + DistributionName(p->distribution)) + "\"";
      knee = p;
    }
    c.AddMarker(p->median_ttf, p->median_idleness, kDistMarker[static_cast<int>(p->distribution)],
                AlgorithmColor(algs, p->algorithm), tip, attrs);
  }
  if (knee) {
    c.AddRing(knee->median_ttf, knee->median_idleness, kKneeColor);
    std::string label = "knee: " + PointName(*knee);
    if (r.bootstrap > 0) label += " (" + F("%.1f", 100 * knee->knee_rate) + "% of resamples)";
    c.SetCornerNote(label, kKneeColor);
  }
  std::vector<LegendEntry> legend;
  for (const std::string& a : algs) legend.push_back({AlgorithmLabel(a), AlgorithmColor(algs, a), false, false, Marker::kCircle});
  for (int d = 0; d < kDistributionCount; ++d) {
    legend.push_back({DistributionName(static_cast<Distribution>(d)), "#bbbbbb", false, false, kDistMarker[d]});
  }
  legend.push_back({"Pareto front", "#555", true, true, Marker::kCircle});
  legend.push_back({"knee", kKneeColor, false, false, Marker::kCircle, true});
  c.SetLegend(std::move(legend));
  std::string out = "<figure>" + c.Svg();
  out += "<figcaption>Colour: algorithm; shape: distribution. Each point is the median over its cell's units. ";
  if (others && std::isfinite(ap_lo)) {
    out += "As in the paper's figure the axis is cropped: All Patrol points lie off the right edge at TTF " +
           F("%.2f", ap_lo) + (ap_hi > ap_lo + 0.005 ? F("&ndash;%.2f", ap_hi) : "") + ". ";
  }
  out += "Hover a point for its values.</figcaption></figure>\n";
  return out;
}

// The points of one PM as a table, in a <details> (no script needed).
std::string PointTable(const AnalysisReport& r, bool pm) {
  std::string out = "<details><summary>The points (PM = " + std::string(pm ? "true" : "false") +
                    ")</summary><table class=\"data\"><tr><th>algorithm</th><th>distribution</th><th>" +
                    (r.unit == AnalysisUnit::kConfiguration ? "configs" : "trials") +
                    "</th><th>median idleness</th><th>median TTF</th><th>front</th><th>knee</th><th>P(front)</th><th>P(knee)</th><th>P(knee of its algorithm)</th></tr>\n";
  for (const ParetoPoint& p : r.points) {
    if (p.pm != pm) continue;
    out += "<tr><td>" + H(AlgorithmLabel(p.algorithm)) + "</td><td>" + DistributionName(p.distribution) + "</td><td>" +
           std::to_string(p.units) + "</td><td>" + F("%.4f", p.median_idleness) + "</td><td>" + F("%.3f", p.median_ttf) +
           "</td><td>" + (p.on_front ? "yes" : "") + "</td><td>" + (p.knee ? "<b>KNEE</b>" : "") + "</td><td>" +
           (r.bootstrap ? Pct(p.front_rate) : "-") + "</td><td>" + (r.bootstrap ? Pct(p.knee_rate) : "-") + "</td><td>" +
           (r.bootstrap ? Pct(p.algorithm_knee_rate) : "-") + (p.algorithm_knee ? " (its knee)" : "") + "</td></tr>\n";
  }
  return out + "</table></details>\n";
}

// Figure 2: PSO's success rate by communication range, per distribution.
std::string SuccessFigure(std::span<const TrialRow> rows, const ReproductionOptions& o) {
  std::vector<TrialRow> subset;
  for (const TrialRow& t : rows) {
    if ((t.map == "cumberland" && t.n == 6) || (t.map == "office" && t.n == 12)) subset.push_back(t);
  }
  std::string which = "Cumberland N = 6 and Office N = 12, the groups of the paper's caption";
  if (subset.empty()) {
    subset.assign(rows.begin(), rows.end());
    which = "every (map, N) of this table (it has neither of the paper's caption groups, Cumberland N = 6 and Office N = 12)";
  }
  bool has_pso = false;
  for (const TrialRow& t : subset) has_pso |= t.algorithm == "pso";
  if (!has_pso) return "<p>No PSO trials: the paper's success-rate figure is of PSO.</p>\n";
  AnalysisOptions ao;
  ao.bootstrap = 0;
  ao.threads = o.threads;
  const AnalysisReport r = Analyze(subset, ao);
  std::vector<std::string> ranges;
  for (const SuccessRate& s : r.success) {
    if (std::find(ranges.begin(), ranges.end(), s.comm_range) == ranges.end()) ranges.push_back(s.comm_range);
  }
  std::sort(ranges.begin(), ranges.end(), [](const auto& a, const auto& b) { return RangeKey(a) < RangeKey(b); });
  std::vector<AxisTick> ticks;
  for (std::size_t i = 0; i < ranges.size(); ++i) ticks.push_back({static_cast<double>(i), RangeLabel(ranges[i])});
  std::string out = "<div class=\"row\">";
  for (bool pm : {true, false}) {
    SvgChart c(std::string("success-pm-") + (pm ? "true" : "false"), 560, 360,
               std::string("PSO, PM = ") + (pm ? "true" : "false") + ": search success rate");
    c.SetX(-0.3, ranges.size() - 0.7, "communication range", ticks);
    c.SetY(-0.04, 1.04, "share of trials that found the source",
           {{0, "0%"}, {0.2, "20%"}, {0.4, "40%"}, {0.6, "60%"}, {0.8, "80%"}, {1.0, "100%"}});
    std::vector<LegendEntry> legend;
    for (int d = 0; d < kDistributionCount; ++d) {
      std::vector<double> x, y;
      for (const SuccessRate& s : r.success) {
        if (s.pm != pm || s.algorithm != "pso" || static_cast<int>(s.distribution) != d) continue;
        const double xi = std::find(ranges.begin(), ranges.end(), s.comm_range) - ranges.begin();
        x.push_back(xi);
        y.push_back(s.rate());
        c.AddMarker(xi, s.rate(), kDistMarker[d], kDistColor[d],
                    std::string(DistributionName(static_cast<Distribution>(d))) + " at " + RangeLabel(s.comm_range) +
                        ": " + Pct(s.rate()) + " (" + std::to_string(s.found) + " of " + std::to_string(s.units) + ")",
                    "", 4.5);
      }
      if (x.empty()) continue;
      c.AddLine(x, y, kDistColor[d], false);
      legend.push_back({DistributionName(static_cast<Distribution>(d)), kDistColor[d], false, false, kDistMarker[d]});
    }
    c.SetLegend(std::move(legend));
    out += c.Svg();
  }
  out += "</div><p class=\"caption\">Trials of " + which +
         ", per distribution (trial unit). The paper's figure shows PM = true only; its text speaks of both.</p>\n";
  return out;
}

// Figure 3: the trade-off by k — raw medians by the share of searchers.
std::string TradeoffFigure(std::span<const TrialRow> rows) {
  std::map<std::pair<std::string, int>, std::map<int, std::pair<std::vector<double>, std::vector<double>>>> by;
  for (const TrialRow& t : rows) {
    auto& v = by[{t.map, t.n}][t.k];
    v.first.push_back(t.idleness);
    v.second.push_back(t.ttf);
  }
  std::string out = "<div class=\"row\">", ends;
  std::map<std::string, std::string> ends_by;  // per (map, N): the medians at k = 0 and k = N
  std::string table = "<details><summary>The medians by k</summary><table class=\"data\"><tr><th>map</th><th>N</th><th>k</th><th>trials</th><th>median idleness (s)</th><th>median TTF (steps)</th></tr>\n";
  for (int metric = 0; metric < 2; ++metric) {
    double y_max = 0;
    struct Series {
      std::string label;
      std::vector<double> x, y;
    };
    std::vector<Series> series;
    for (auto& [group, ks] : by) {
      Series s;
      s.label = group.first + " N=" + std::to_string(group.second);
      for (auto& [k, v] : ks) {
        std::vector<double> a = metric == 0 ? v.first : v.second;
        const double m = MedianInPlace(a);
        s.x.push_back(static_cast<double>(k) / group.second);
        s.y.push_back(m);
        y_max = std::max(y_max, m);
        if (metric == 0) {
          std::vector<double> b = v.second;
          table += "<tr><td>" + H(group.first) + "</td><td>" + std::to_string(group.second) + "</td><td>" +
                   std::to_string(k) + "</td><td>" + std::to_string(v.first.size()) + "</td><td>" + F("%.1f", m) +
                   "</td><td>" + F("%.0f", MedianInPlace(b)) + "</td></tr>\n";
        }
      }
      if (!s.y.empty()) {
        ends_by[s.label] += metric == 0 ? "idleness " + F("%.1f", s.y.front()) + " to " + F("%.1f s", s.y.back())
                                        : ", TTF " + F("%.0f", s.y.front()) + " to " + F("%.0f steps", s.y.back());
      }
      series.push_back(std::move(s));
    }
    SvgChart c(metric == 0 ? "tradeoff-idleness" : "tradeoff-ttf", 560, 360,
               metric == 0 ? "Median idleness by share of searchers" : "Median time to find by share of searchers");
    c.SetX(0, 1, "k / N (share of searchers)");
    c.SetY(0, y_max > 0 ? y_max * 1.1 : 1, metric == 0 ? "median idleness (s)" : "median TTF (steps)");
    std::vector<LegendEntry> legend;
    for (std::size_t i = 0; i < series.size(); ++i) {
      c.AddLine(series[i].x, series[i].y, kPalette[i % 7], false);
      for (std::size_t q = 0; q < series[i].x.size(); ++q) {
        c.AddMarker(series[i].x[q], series[i].y[q], Marker::kCircle, kPalette[i % 7],
                    series[i].label + ", k/N = " + F("%.2f", series[i].x[q]) + ": " + F("%.1f", series[i].y[q]), "", 3.5);
      }
      legend.push_back({series[i].label, kPalette[i % 7], true, false, Marker::kCircle});
    }
    c.SetLegend(std::move(legend));
    out += c.Svg();
  }
  for (const auto& [label, text] : ends_by) ends += (ends.empty() ? " " : "; ") + H(label) + ": " + text;
  out += "</div><p class=\"caption\">Raw (not normalised) medians over every algorithm, range, PM and source of "
         "each (map, N), by k / N. From k = 0 to k = N:" + ends + ".</p>\n";
  return out + table + "</table></details>\n";
}

// The idleness squeeze: where each group's maximum, which sets min-max's
// scale, comes from.
std::string SqueezeSection(std::span<const TrialRow> rows, const AnalysisReport& trial) {
  std::map<std::pair<std::string, int>, std::vector<const TrialRow*>> groups;
  for (const TrialRow& t : rows) groups[{t.map, t.n}].push_back(&t);
  std::string out =
      "<table class=\"data\"><tr><th>map</th><th>N</th><th>trials</th><th>min</th><th>median</th><th>99th "
      "percentile</th><th>max</th><th>median, normalised</th><th>the top 1% of trials by idleness</th></tr>\n";
  int top_total = 0, top_unfound = 0, top_all_search = 0;
  std::map<std::string, int> top_algorithms;
  std::string worst;
  for (auto& [g, v] : groups) {
    std::vector<double> idle;
    for (const TrialRow* t : v) idle.push_back(t->idleness);
    std::sort(idle.begin(), idle.end());
    const auto q = [&](double f) { return idle[static_cast<std::size_t>(std::floor(f * (idle.size() - 1)))]; };
    std::vector<double> copy = idle;
    const double med = MedianInPlace(copy), lo = idle.front(), hi = idle.back();
    std::vector<const TrialRow*> top = v;
    std::sort(top.begin(), top.end(), [](auto a, auto b) { return a->idleness > b->idleness; });
    top.resize(std::max<std::size_t>(1, (v.size() + 99) / 100));
    std::map<std::string, int> cells;
    int unfound = 0;
    for (const TrialRow* t : top) {
      ++cells[AlgorithmLabel(t->algorithm) + " " + DistributionName(DistributionOf(t->k, t->n)) + " at " +
              RangeLabel(t->comm_range)];
      unfound += !t->found;
      top_all_search += t->k == t->n;
      ++top_algorithms[AlgorithmLabel(t->algorithm)];
    }
    top_total += static_cast<int>(top.size());
    top_unfound += unfound;
    std::vector<std::pair<int, std::string>> ranked;
    for (auto& [name, n] : cells) ranked.push_back({-n, name});
    std::sort(ranked.begin(), ranked.end());
    std::string cell = std::to_string(top.size()) + " trials, " + std::to_string(unfound) + " never found the source: ";
    for (std::size_t i = 0; i < ranked.size() && i < 3; ++i) {
      cell += (i ? ", " : "") + ranked[i].second + " (" + std::to_string(-ranked[i].first) + ")";
    }
    if (ranked.size() > 3) cell += ", ...";
    const TrialRow* w = top.front();
    worst += "<li>" + H(g.first) + " N=" + std::to_string(g.second) + ": " + F("%.1f s", w->idleness) + " &mdash; " +
             H(AlgorithmLabel(w->algorithm)) + ", k = " + std::to_string(w->k) + " of " + std::to_string(w->n) + ", " +
             H(RangeLabel(w->comm_range)) + ", PM " + (w->pm ? "true" : "false") + ", source " + H(w->source) +
             ", repeat " + std::to_string(w->repeat) + (w->found ? ", found the source" : ", never found the source") +
             "</li>\n";
    out += "<tr><td>" + H(g.first) + "</td><td>" + std::to_string(g.second) + "</td><td>" + std::to_string(v.size()) +
           "</td><td>" + F("%.1f", lo) + "</td><td>" + F("%.1f", med) + "</td><td>" + F("%.1f", q(0.99)) + "</td><td>" +
           F("%.1f", hi) + "</td><td>" + F("%.4f", MinMaxNormalise(med, lo, hi)) + "</td><td>" + H(cell) + "</td></tr>\n";
  }
  out += "</table>\n<p>The single highest idleness of each group:</p><ul>\n" + worst + "</ul>\n";
  double cell_lo = INFINITY, cell_hi = -INFINITY;
  for (const ParetoPoint& p : trial.points) {
    if (p.distribution == Distribution::kAllPatrol) continue;
    cell_lo = std::min(cell_lo, p.median_idleness);
    cell_hi = std::max(cell_hi, p.median_idleness);
  }
  std::string algs;
  for (auto& [a, n] : top_algorithms) algs += (algs.empty() ? "" : ", ") + a + " " + std::to_string(n);
  out += "<p>Over all groups, of the " + std::to_string(top_total) + " trials in the top 1%, " +
         std::to_string(top_unfound) + " never found the source and " + std::to_string(top_all_search) +
         " are All Search teams (by algorithm: " + H(algs) + ").";
  if (std::isfinite(cell_lo)) {
    out += " Min-max normalisation divides by these maxima, so the distribution medians of normalised idleness "
           "(All Patrol aside) span " + F("%.4f", cell_lo) + "&ndash;" + F("%.4f", cell_hi) + ".";
  }
  out += "</p>\n";
  return out;
}

std::string Describe(const PaperClaim& c) {
  const std::string pm = std::string("PM ") + (c.pm ? "true" : "false");
  const std::string alg = AlgorithmLabel(c.algorithm);
  switch (c.kind) {
    case ClaimKind::kBootstrap:
      return "bootstrap resamples";
    case ClaimKind::kKnee:
      return pm + ": " + (c.all_algorithms ? "the knee over all algorithms" : "the knee of " + alg + "'s own front");
    case ClaimKind::kKneeRate:
      return pm + ": how often " + alg + " " + DistributionName(c.distribution) + " is the knee" +
             (c.all_algorithms ? "" : " of " + alg + "'s front");
    case ClaimKind::kFrontRate:
      return pm + ": how often " + alg + " " + DistributionName(c.distribution) + " is Pareto-optimal";
    case ClaimKind::kMedianChange:
      return pm + ", " + alg + ": median " + (c.metric == "ttf" ? "TTF" : "idleness") + " of " +
             DistributionName(c.group) + " against " + DistributionName(c.against);
    case ClaimKind::kMwU:
    case ClaimKind::kMwP:
    case ClaimKind::kMwR:
      return pm + ", " + alg + ", " + (c.metric == "ttf" ? "TTF" : "idleness") + ", Mann-Whitney " +
             DistributionName(c.group) + " vs " + DistributionName(c.against) + ": " +
             (c.kind == ClaimKind::kMwU ? "U" : c.kind == ClaimKind::kMwP ? "p" : "r");
    case ClaimKind::kSuccessRate:
      return pm + ", " + alg + ", " + RangeLabel(c.comm_range) + ": success rate of " + DistributionName(c.distribution);
    case ClaimKind::kFisherOr:
    case ClaimKind::kFisherP:
      return pm + ", " + alg + ", " + RangeLabel(c.comm_range) + ": Fisher " + DistributionName(c.group) + " vs " +
             DistributionName(c.against) + ", " + (c.kind == ClaimKind::kFisherOr ? "odds ratio" : "p");
  }
  return "";
}

// A claim's value for its cell: one line per communication range when it
// was checked at several.
std::string CellValue(const ClaimResult& res) {
  if (res.cases.size() < 2) return H(res.value);
  std::string out;
  int agree = 0;
  for (const ClaimCase& c : res.cases) {
    out += "<span class=\"" + std::string(c.verdict == Verdict::kAgrees ? "ok" : "no") + "\">" +
           H(RangeLabel(c.comm_range) + ": " + c.value) + "</span><br>";
    agree += c.verdict == Verdict::kAgrees;
  }
  return out + "agrees at " + std::to_string(agree) + " of " + std::to_string(res.cases.size()) + " ranges";
}

const char* kStyle = R"css(
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;max-width:1240px;margin:24px auto;padding:0 20px;color:#1c1c1c;line-height:1.45}
h1{font-size:1.6em;margin-bottom:4px} h2{margin-top:1.8em;border-bottom:1px solid #ddd;padding-bottom:4px}
.meta{color:#555} .row{display:flex;flex-wrap:wrap;gap:16px} figure{margin:0;max-width:600px} figcaption,.caption{color:#555;font-size:.92em;max-width:1180px}
table{border-collapse:collapse;margin:10px 0} td,th{border:1px solid #d4d4d4;padding:4px 7px;vertical-align:top;text-align:left}
th{background:#f1f1f1} table.data td{font-variant-numeric:tabular-nums}
table.claims td.what{max-width:300px} table.claims td.v{max-width:240px;font-variant-numeric:tabular-nums}
.agrees{background:#e3f4e1} .differs{background:#fbe3e1} .na{background:#f0f0f0;color:#666}
.badge{display:inline-block;font-size:.78em;font-weight:bold;padding:0 5px;border-radius:3px;margin-left:4px}
.agrees .badge{background:#2e7d32;color:#fff} .differs .badge{background:#c62828;color:#fff} .na .badge{background:#888;color:#fff}
details{margin:6px 0} summary{cursor:pointer;color:#0b57a4} .quote{font-size:.86em;color:#555;font-style:italic}
.summary td{text-align:right} td .ok{color:#1b5e20} td .no{color:#8e1b1b}
)css";

}  // namespace

Reproduction BuildReproduction(std::span<const TrialRow> rows, const PaperNumbers& paper,
                               const ReproductionOptions& o) {
  std::vector<UnitRun> runs;
  for (int u = 0; u < 3; ++u) {
    AnalysisOptions ao;
    ao.bootstrap = o.bootstrap;
    ao.seed = o.seed;
    ao.threads = o.threads;
    ao.unit = u == 0 ? AnalysisUnit::kTrial : AnalysisUnit::kConfiguration;
    ao.aggregate = u == 2 ? Aggregate::kMean : Aggregate::kMedian;
    runs.push_back({u == 0 ? "trial" : u == 1 ? "configuration_median" : "configuration_mean",
                    u == 0 ? "trial (default)" : u == 1 ? "configuration, median" : "configuration, mean",
                    Analyze(rows, ao)});
  }
  const AnalysisReport& trial = runs[0].report;
  Reproduction out;
  nlohmann::json j;
  j["source"] = o.source;
  j["trials"] = trial.trials;
  j["bootstrap"] = o.bootstrap;
  j["seed"] = o.seed;
  j["units"] = nlohmann::json::array();
  for (const UnitRun& u : runs) j["units"].push_back(u.key);
  for (const UnitRun& u : runs) {
    for (const ParetoPoint& p : u.report.points) {
      if (p.knee) j["knees"][u.key][p.pm ? "pm_true" : "pm_false"] = p.algorithm + "|" + DistributionName(p.distribution);
    }
  }

  // The table.
  std::string table =
      "<table class=\"claims\"><tr><th>what</th><th>paper</th>";
  for (const UnitRun& u : runs) table += "<th>vigil, unit: " + H(u.label) + "</th>";
  table += "</tr>\n";
  j["claims"] = nlohmann::json::array();
  std::map<std::string, std::array<int, 3>> per_unit;  // agrees, differs, n/a
  for (const PaperClaim& c : paper.claims) {
    nlohmann::json jc = {{"id", c.id},       {"kind", ClaimKindName(c.kind)}, {"paper", c.text},
                         {"where", c.where}, {"quote", c.quote},            {"rule", RuleText(c.kind)}};
    // The paper's number as a number too (not for a knee), for programs
    // that measure how far vigil is from it rather than read the verdict.
    if (c.kind != ClaimKind::kKnee) {
      jc["paper_value"] = c.value;
      jc["paper_below"] = c.below;
    }
    if (c.kind == ClaimKind::kMwU) jc["paper_n1_times_n2"] = c.n1_times_n2;
    table += "<tr data-claim=\"" + H(c.id) + "\"><td class=\"what\">" + H(Describe(c)) +
             "<details><summary>" + H(c.where) + "</summary><div class=\"quote\">&ldquo;" + H(c.quote) +
             "&rdquo;</div>" + (c.note.empty() ? "" : "<div>" + H(c.note) + "</div>") + "<div>Rule: " +
             H(RuleText(c.kind)) + ".</div></details></td><td class=\"paper\">" + H(c.text) + "</td>";
    for (const UnitRun& u : runs) {
      const ClaimResult res = EvaluateClaim(c, u.report);
      const char* cls = res.verdict == Verdict::kAgrees ? "agrees" : res.verdict == Verdict::kDiffers ? "differs" : "na";
      table += std::string("<td class=\"v ") + cls + "\" data-unit=\"" + u.key + "\" data-verdict=\"" +
               VerdictName(res.verdict) + "\">" + CellValue(res) + "<span class=\"badge\">" + VerdictName(res.verdict) +
               "</span></td>";
      auto& count = per_unit[u.key];
      ++count[res.verdict == Verdict::kAgrees ? 0 : res.verdict == Verdict::kDiffers ? 1 : 2];
      out.agrees += res.verdict == Verdict::kAgrees;
      out.differs += res.verdict == Verdict::kDiffers;
      out.not_available += res.verdict == Verdict::kNotAvailable;
      nlohmann::json cases = nlohmann::json::array();
      for (const ClaimCase& cc : res.cases) {
        nlohmann::json jcase = {{"comm_range", cc.comm_range}, {"value", cc.value}, {"verdict", VerdictName(cc.verdict)}};
        // null when there is no number or it is infinite (the value says which).
        jcase["number"] = std::isfinite(cc.number) ? nlohmann::json(cc.number) : nlohmann::json(nullptr);
        if (c.kind == ClaimKind::kMwU) jcase["n1_times_n2"] = cc.pairs;
        cases.push_back(std::move(jcase));
      }
      jc["vigil"][u.key] = {{"value", res.value}, {"verdict", VerdictName(res.verdict)}, {"cases", cases}};
    }
    table += "</tr>\n";
    j["claims"].push_back(std::move(jc));
  }
  table += "</table>\n";

  std::string h = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>vigil: reproduction of "
                  "York et al., SAC '26</title>\n<style>" + std::string(kStyle) + "</style></head><body>\n";
  h += "<h1>Reproducing York et al. (SAC '26), section 3</h1>\n";
  h += "<p class=\"meta\">" + H(paper.paper) + ". Data: " + H(o.source) + " &mdash; " + std::to_string(trial.trials) +
       " trials in " + std::to_string(trial.groups.size()) + " (map, N) groups (";
  for (std::size_t i = 0; i < trial.groups.size(); ++i) {
    const GroupRange& g = trial.groups[i];
    h += (i ? ", " : "") + H(g.map) + " N=" + std::to_string(g.n) + ": " + std::to_string(g.trials);
  }
  h += "); bootstrap " + std::to_string(o.bootstrap) + " resamples, seed " + std::to_string(o.seed) +
       ". Made by <code>vigil report</code>; the same numbers as <code>vigil analyze</code> of this table.</p>\n";
  h += "<table class=\"summary\"><tr><th>unit of analysis</th><th>agrees</th><th>differs</th><th>n/a</th></tr>\n";
  for (const UnitRun& u : runs) {
    const auto& c = per_unit[u.key];
    h += "<tr><td style=\"text-align:left\">" + H(u.label) + "</td><td>" + std::to_string(c[0]) + "</td><td>" +
         std::to_string(c[1]) + "</td><td>" + std::to_string(c[2]) + "</td></tr>\n";
  }
  h += "</table>\n<p>Units (docs/STATISTICS.md): <b>trial</b> &mdash; every trial is a value (the paper's unit, "
       "as its U, p and odds ratio show); <b>configuration</b> &mdash; each configuration's repeats collapsed into "
       "their median or mean first. The figures show the trial unit.</p>\n";

  h += "<h2>1. The trade-off: Pareto front per PM</h2>\n<div class=\"row\">";
  h += ParetoFigure(trial, true) + ParetoFigure(trial, false) + "</div>\n";
  h += PointTable(trial, true) + PointTable(trial, false);
  h += "<h2>2. Search success by communication range</h2>\n" + SuccessFigure(rows, o);
  h += "<h2>3. The trade-off by k</h2>\n" + TradeoffFigure(rows);
  h += "<h2>4. Every number of the paper's section 3 beside vigil's</h2>\n";
  h += "<p>Each row is one number the paper states (open <i>section 3, paragraph n</i> for its sentence, how it "
       "was matched to vigil's data, and the rule). A cell is <span class=\"agrees\">&nbsp;agrees&nbsp;</span> "
       "or <span class=\"differs\">&nbsp;differs&nbsp;</span> by that rule, and <span class=\"na\">&nbsp;n/a&nbsp;"
       "</span> when this data cannot answer (no bootstrap, or no trials of that range). Tests the paper ran "
       "within one communication range, without saying which, are checked at every range, and agree only if they "
       "agree at each.</p>\n";
  h += table;
  h += "<h3>How agreement is decided</h3><ul>\n";
  for (ClaimKind k : {ClaimKind::kBootstrap, ClaimKind::kKnee, ClaimKind::kKneeRate, ClaimKind::kFrontRate,
                      ClaimKind::kMedianChange, ClaimKind::kMwU, ClaimKind::kMwP, ClaimKind::kMwR,
                      ClaimKind::kSuccessRate, ClaimKind::kFisherOr, ClaimKind::kFisherP}) {
    h += "<li><b>" + std::string(ClaimKindName(k)) + "</b>: " + H(RuleText(k)) + ".</li>\n";
  }
  h += "</ul>\n";
  h += "<h2>5. The idleness squeeze</h2>\n";
  h += "<p>Idleness and TTF are min-max normalised within each (map, N), as the paper does: 0 is the group's best "
       "trial and 1 its worst. Its worst idleness comes from a few trials far above the rest, so the typical trial "
       "lands near 0 and the distribution medians crowd together on the idleness axis. Where the maxima come "
       "from:</p>\n";
  h += SqueezeSection(rows, trial);
  h += "<p><b>What to make of it.</b> Min-max maps each group's idleness onto 0..1 by that group's own extremes. "
       "Within a group it keeps the order of the trials, but every cell above pools the groups (all maps and N), so "
       "a group whose maximum lies far out adds values squeezed towards 0, and the pooled medians, tests and knees "
       "depend on how far out each group's maximum lies. The knee, the front point nearest the origin, also weighs "
       "the two axes by these scales: with idleness squeezed into a few hundredths while TTF spreads over tenths, "
       "the distance is almost the TTF alone, which pulls the knee towards the searcher-heavy end of the front. "
       "Compare orders and fronts with the paper's figure, not distances. The trials that set the maxima are a "
       "property of the model (docs/MODEL.md: searchers never give up, PSO's stand-still rule), not of the "
       "analysis; vigil keeps the paper's normalisation and offers no other.</p>\n";
  h += "</body></html>\n";
  out.html = std::move(h);
  // Bytes that are not UTF-8 (a table from elsewhere) become U+FFFD.
  out.json = j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  return out;
}

}  // namespace vigil
