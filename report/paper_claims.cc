// The paper's numbers and the agreement rules. The tolerances are vigil's
// choice, not the paper's: the paper prints shares to the percent and
// bootstrap rates that move by tens of percent between its own candidate
// knees (52% against 28%), so a rate within 10 points is "the same finding";
// success rates are counts of hundreds of trials, so 5 points; effect sizes
// within 0.1 of r; a p value agrees when it is on the same side of 0.05 (or
// below the paper's bound when the paper gives one).
#include "report/paper_claims.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace vigil {
namespace {

constexpr double kRateTolerance = 0.10;
constexpr double kChangeTolerance = 0.10;
constexpr double kSuccessTolerance = 0.05;
constexpr double kRTolerance = 0.10;
constexpr double kUTolerance = 0.05;  // of n1 n2
constexpr double kAlpha = 0.05;
constexpr double kOddsFactor = 2.0;

struct KindInfo {
  ClaimKind kind;
  const char* name;
};
constexpr KindInfo kKinds[] = {
    {ClaimKind::kBootstrap, "bootstrap"},       {ClaimKind::kKnee, "knee"},
    {ClaimKind::kKneeRate, "knee_rate"},        {ClaimKind::kFrontRate, "front_rate"},
    {ClaimKind::kMedianChange, "median_change"}, {ClaimKind::kMwU, "mw_u"},
    {ClaimKind::kMwP, "mw_p"},                  {ClaimKind::kMwR, "mw_r"},
    {ClaimKind::kSuccessRate, "success_rate"},  {ClaimKind::kFisherOr, "fisher_or"},
    {ClaimKind::kFisherP, "fisher_p"},
};

std::string F(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}
std::string Pct(double v) { return F("%.1f%%", 100 * v); }
std::string PText(double p) { return p < 0.001 ? "<0.001" : F("%.3f", p); }
std::string RangeText(const std::string& r) { return r == "global" ? r : r + " m"; }

bool IsPerRange(ClaimKind k) {
  return k == ClaimKind::kMedianChange || k == ClaimKind::kMwU || k == ClaimKind::kMwP || k == ClaimKind::kMwR;
}

Verdict Is(bool agrees) { return agrees ? Verdict::kAgrees : Verdict::kDiffers; }

Verdict PVerdict(const PaperClaim& c, double p) {
  if (c.below) return Is(p < c.value);
  return Is((p < kAlpha) == (c.value < kAlpha));
}

const ParetoPoint* FindPoint(const AnalysisReport& r, const PaperClaim& c) {
  for (const ParetoPoint& p : r.points) {
    if (p.pm == c.pm && p.algorithm == c.algorithm && p.distribution == c.distribution) return &p;
  }
  return nullptr;
}

std::string PointName(const ParetoPoint& p, bool with_algorithm) {
  std::string alg = p.algorithm == "hcpso" ? "HC-PSO" : p.algorithm == "pso" ? "PSO" : p.algorithm == "ecoli" ? "ECOLI" : p.algorithm;
  return with_algorithm ? alg + " " + DistributionName(p.distribution) : DistributionName(p.distribution);
}

// A per-range Mann-Whitney case, in the paper's orientation (`group` first).
ClaimCase RankCase(const PaperClaim& c, const RankTest& t) {
  ClaimCase out;
  out.comm_range = t.comm_range;
  const MannWhitneyResult& m = t.result;
  const double pairs = static_cast<double>(m.n1) * static_cast<double>(m.n2);
  const bool group_first = t.group1 == c.group;
  const double u_group = group_first ? m.u1 : pairs - m.u1;
  switch (c.kind) {
    case ClaimKind::kMedianChange: {
      const double mg = group_first ? t.median1 : t.median2, ma = group_first ? t.median2 : t.median1;
      if (ma == 0) {
        out.value = "median of " + std::string(DistributionName(c.against)) + " is 0";
        return out;
      }
      const double change = (mg - ma) / ma;
      out.number = change;
      out.value = F("%+.0f%%", 100 * change);
      out.verdict = Is(std::fabs(change - c.value) <= kChangeTolerance);
      return out;
    }
    case ClaimKind::kMwU:
      out.number = u_group;
      out.pairs = pairs;
      out.value = F("U=%.1f", u_group) + F(" (n1 n2 = %.0f)", pairs);
      out.verdict = Is(pairs == c.n1_times_n2 && std::fabs(u_group - c.value) <= kUTolerance * pairs);
      return out;
    case ClaimKind::kMwP: {
      const double p = m.p / 2;  // one-sided, in the observed direction
      out.number = p;
      out.value = p < 0.001 ? "p<0.001" : "p=" + PText(p);
      out.verdict = PVerdict(c, p);
      return out;
    }
    case ClaimKind::kMwR: {
      if (pairs == 0) return out;
      const double r = 1 - 2 * u_group / pairs;
      out.number = r;
      out.value = F("r=%.3f", r);
      out.verdict = Is(std::fabs(r - c.value) <= kRTolerance);
      return out;
    }
    default:
      return out;
  }
}

}  // namespace

const char* VerdictName(Verdict v) {
  return v == Verdict::kAgrees ? "agrees" : v == Verdict::kDiffers ? "differs" : "n/a";
}

const char* ClaimKindName(ClaimKind kind) {
  for (const KindInfo& k : kKinds) {
    if (k.kind == kind) return k.name;
  }
  return "?";
}

std::optional<Distribution> DistributionFromName(std::string_view name) {
  for (int i = 0; i < kDistributionCount; ++i) {
    const auto d = static_cast<Distribution>(i);
    if (name == DistributionName(d)) return d;
  }
  return std::nullopt;
}

std::string RuleText(ClaimKind kind) {
  switch (kind) {
    case ClaimKind::kBootstrap:
      return "agrees when the report ran the same number of bootstrap resamples";
    case ClaimKind::kKnee:
      return "agrees when vigil's knee (of the full data) is the same algorithm and distribution";
    case ClaimKind::kKneeRate:
      return "vigil's bootstrap knee rate of the paper's point; agrees within " + F("%.0f", 100 * kRateTolerance) +
             " percentage points";
    case ClaimKind::kFrontRate:
      return "vigil's bootstrap Pareto-optimal rate of the paper's point; agrees within " +
             F("%.0f", 100 * kRateTolerance) + " percentage points";
    case ClaimKind::kMedianChange:
      return "relative change of the median normalised value, at every communication range; agrees within " +
             F("%.0f", 100 * kChangeTolerance) + " percentage points at each";
    case ClaimKind::kMwU:
      return "U of the paper's first group at every range; agrees when n1 n2 is the paper's and U is within " +
             F("%.0f", 100 * kUTolerance) + "% of n1 n2 at each";
    case ClaimKind::kMwP:
      return "one-sided p (vigil's two-sided p / 2) at every range; agrees when below the paper's bound, or on the "
             "same side of 0.05 as the paper's p, at each";
    case ClaimKind::kMwR:
      return "rank-biserial r in the paper's sign (1 - 2U/(n1 n2), U of the paper's first group) at every range; "
             "agrees within " + F("%.2f", kRTolerance) + " at each";
    case ClaimKind::kSuccessRate:
      return "share of units that found the source; agrees within " + F("%.0f", 100 * kSuccessTolerance) +
             " percentage points";
    case ClaimKind::kFisherOr:
      return "sample odds ratio (a d)/(b c); agrees on the same side of 1 and within a factor of " +
             F("%.0f", kOddsFactor);
    case ClaimKind::kFisherP:
      return "two-sided p; agrees when below the paper's bound, or on the same side of 0.05";
  }
  return "";
}

Result<PaperNumbers> ParsePaperNumbers(std::string_view json_text, const std::string& source) {
  nlohmann::json doc = nlohmann::json::parse(json_text, nullptr, false);
  if (doc.is_discarded()) return Status::InvalidArgument(source + ": not valid JSON");
  if (!doc.is_object() || !doc.contains("claims") || !doc["claims"].is_array()) {
    return Status::InvalidArgument(source + ": field 'claims': must be an array of claims");
  }
  PaperNumbers out;
  if (doc.contains("about") && doc["about"].is_string()) out.about = doc["about"].get<std::string>();
  if (doc.contains("paper") && doc["paper"].is_string()) out.paper = doc["paper"].get<std::string>();
  const nlohmann::json& claims = doc["claims"];
  for (std::size_t i = 0; i < claims.size(); ++i) {
    const nlohmann::json& j = claims[i];
    std::string where = source + ": claims[" + std::to_string(i) + "]";
    if (!j.is_object()) return Status::InvalidArgument(where + ": must be an object");
    if (j.contains("id") && j["id"].is_string()) where += " (" + j["id"].get<std::string>() + ")";
    auto bad = [&](const std::string& field, const std::string& why) {
      return Status::InvalidArgument(where + ": field '" + field + "': " + why);
    };
    auto str = [&](const char* field, std::string& into) -> Status {
      if (!j.contains(field) || !j[field].is_string() || j[field].get<std::string>().empty()) {
        return bad(field, "must be a non-empty string");
      }
      into = j[field].get<std::string>();
      return Status::Ok();
    };
    auto dist = [&](const char* field, Distribution& into) -> Status {
      std::string name;
      if (Status s = str(field, name); !s.ok()) return s;
      auto d = DistributionFromName(name);
      if (!d) return bad(field, "'" + name + "' is not a distribution (All Patrol, Patrol Skew, 50/50, Search Skew, All Search)");
      into = *d;
      return Status::Ok();
    };
    PaperClaim c;
    std::string kind;
    for (const char* f : {"id", "kind", "text", "where", "quote"}) {
      std::string v;
      if (Status s = str(f, v); !s.ok()) return s;
    }
    c.id = j["id"].get<std::string>();
    kind = j["kind"].get<std::string>();
    c.text = j["text"].get<std::string>();
    c.where = j["where"].get<std::string>();
    c.quote = j["quote"].get<std::string>();
    if (j.contains("note") && j["note"].is_string()) c.note = j["note"].get<std::string>();
    bool known = false;
    for (const KindInfo& k : kKinds) {
      if (kind == k.name) {
        c.kind = k.kind;
        known = true;
      }
    }
    if (!known) return bad("kind", "'" + kind + "' is not a claim kind");
    for (const PaperClaim& other : out.claims) {
      if (other.id == c.id) return bad("id", "'" + c.id + "' is used twice");
    }
    if (c.kind != ClaimKind::kKnee) {
      if (!j.contains("value") || !j["value"].is_number()) return bad("value", "must be a number");
      c.value = j["value"].get<double>();
      if (!std::isfinite(c.value)) return bad("value", "must be finite");
    }
    if (j.contains("bound")) {
      if (!j["bound"].is_string() || j["bound"].get<std::string>() != "below") return bad("bound", "must be \"below\"");
      c.below = true;
    }
    if (c.kind == ClaimKind::kBootstrap) {
      out.claims.push_back(std::move(c));
      continue;
    }
    if (!j.contains("pm") || !j["pm"].is_boolean()) return bad("pm", "must be true or false");
    c.pm = j["pm"].get<bool>();
    if (Status s = str("algorithm", c.algorithm); !s.ok()) return s;
    switch (c.kind) {
      case ClaimKind::kKnee:
      case ClaimKind::kKneeRate:
      case ClaimKind::kFrontRate: {
        std::string scope;
        if (Status s = str("scope", scope); !s.ok()) return s;
        if (scope != "all" && scope != "algorithm") return bad("scope", "must be \"all\" or \"algorithm\"");
        if (scope == "algorithm" && c.kind == ClaimKind::kFrontRate) {
          return bad("scope", "a front rate is of the front over all algorithms (\"all\")");
        }
        c.all_algorithms = scope == "all";
        if (Status s = dist("distribution", c.distribution); !s.ok()) return s;
        break;
      }
      case ClaimKind::kSuccessRate:
        if (Status s = str("comm_range", c.comm_range); !s.ok()) return s;
        if (Status s = dist("distribution", c.distribution); !s.ok()) return s;
        break;
      case ClaimKind::kFisherOr:
      case ClaimKind::kFisherP:
        if (Status s = str("comm_range", c.comm_range); !s.ok()) return s;
        [[fallthrough]];
      default:  // the Mann-Whitney kinds and the median change
        if (Status s = dist("group", c.group); !s.ok()) return s;
        if (Status s = dist("against", c.against); !s.ok()) return s;
        if (c.group == c.against) return bad("against", "must differ from 'group'");
        if (IsPerRange(c.kind)) {
          if (Status s = str("metric", c.metric); !s.ok()) return s;
          if (c.metric != "idleness" && c.metric != "ttf") return bad("metric", "must be \"idleness\" or \"ttf\"");
        }
        if (c.kind == ClaimKind::kMwU) {
          if (!j.contains("n1_times_n2") || !j["n1_times_n2"].is_number() || j["n1_times_n2"].get<double>() <= 0) {
            return bad("n1_times_n2", "must be a positive number (the paper's n1 n2)");
          }
          c.n1_times_n2 = j["n1_times_n2"].get<double>();
        }
        break;
    }
    out.claims.push_back(std::move(c));
  }
  if (out.claims.empty()) return Status::InvalidArgument(source + ": field 'claims': no claims");
  return out;
}

ClaimResult EvaluateClaim(const PaperClaim& c, const AnalysisReport& r) {
  ClaimResult out;
  auto single = [&](std::string value, Verdict v, double number = std::numeric_limits<double>::quiet_NaN()) {
    out.cases.push_back({"", value, v, number});
    out.value = std::move(value);
    out.verdict = v;
    return out;
  };
  switch (c.kind) {
    case ClaimKind::kBootstrap:
      return single(F("%.0f", r.bootstrap), Is(r.bootstrap == c.value), r.bootstrap);
    case ClaimKind::kKnee: {
      for (const ParetoPoint& p : r.points) {
        if (p.pm != c.pm) continue;
        if (c.all_algorithms ? p.knee : (p.algorithm == c.algorithm && p.algorithm_knee)) {
          const bool same = p.algorithm == c.algorithm && p.distribution == c.distribution;
          return single(PointName(p, c.all_algorithms), Is(same));
        }
      }
      return single("no knee", Verdict::kNotAvailable);
    }
    case ClaimKind::kKneeRate:
    case ClaimKind::kFrontRate: {
      const ParetoPoint* p = FindPoint(r, c);
      if (!p) return single("no such point", Verdict::kNotAvailable);
      if (r.bootstrap == 0) return single("no bootstrap", Verdict::kNotAvailable);
      const double v = c.kind == ClaimKind::kFrontRate ? p->front_rate
                       : c.all_algorithms                ? p->knee_rate
                                                         : p->algorithm_knee_rate;
      return single(Pct(v), Is(std::fabs(v - c.value) <= kRateTolerance), v);
    }
    case ClaimKind::kSuccessRate:
      for (const SuccessRate& s : r.success) {
        if (s.pm == c.pm && s.algorithm == c.algorithm && s.comm_range == c.comm_range &&
            s.distribution == c.distribution) {
          return single(Pct(s.rate()) + " (" + std::to_string(s.found) + " of " + std::to_string(s.units) + ")",
                        Is(std::fabs(s.rate() - c.value) <= kSuccessTolerance), s.rate());
        }
      }
      return single("no " + RangeText(c.comm_range) + " data", Verdict::kNotAvailable);
    case ClaimKind::kFisherOr:
    case ClaimKind::kFisherP:
      for (const SuccessTest& t : r.success_tests) {
        if (t.pm != c.pm || t.algorithm != c.algorithm || t.comm_range != c.comm_range) continue;
        const bool forward = t.group1 == c.group && t.group2 == c.against;
        const bool backward = t.group1 == c.against && t.group2 == c.group;
        if (!forward && !backward) continue;
        if (c.kind == ClaimKind::kFisherP) {
          return single(t.result.p < 0.001 ? "p<0.001" : "p=" + PText(t.result.p), PVerdict(c, t.result.p), t.result.p);
        }
        double odds = t.result.odds_ratio;
        if (backward) odds = odds == 0 ? INFINITY : 1 / odds;
        if (std::isnan(odds)) return single("undefined (no successes or failures)", Verdict::kNotAvailable);
        const bool same_side = (odds > 1) == (c.value > 1);
        const bool near = std::isfinite(odds) && odds > 0 && std::fabs(std::log(odds / c.value)) <= std::log(kOddsFactor);
        return single(std::isfinite(odds) ? F("OR=%.1f", odds) : "OR=inf", Is(same_side && near), odds);
      }
      return single("no " + RangeText(c.comm_range) + " data", Verdict::kNotAvailable);
    default:
      break;
  }
  // The per-range kinds: every range the data has.
  const Distribution g1 = std::min(c.group, c.against), g2 = std::max(c.group, c.against);
  bool all_agree = true;
  for (const RankTest& t : r.range_rank_tests) {
    if (t.pm != c.pm || t.algorithm != c.algorithm || t.metric != c.metric || t.group1 != g1 || t.group2 != g2) continue;
    ClaimCase cc = RankCase(c, t);
    all_agree &= cc.verdict == Verdict::kAgrees;
    if (!out.value.empty()) out.value += "; ";
    out.value += RangeText(t.comm_range) + ": " + cc.value;
    out.cases.push_back(std::move(cc));
  }
  if (out.cases.empty()) {
    out.value = "no such groups";
    return out;
  }
  int agree = 0;
  for (const ClaimCase& cc : out.cases) agree += cc.verdict == Verdict::kAgrees;
  out.verdict = all_agree ? Verdict::kAgrees : Verdict::kDiffers;
  if (!all_agree && agree > 0) {
    out.value += " (agrees at " + std::to_string(agree) + " of " + std::to_string(out.cases.size()) + " ranges)";
  }
  return out;
}

}  // namespace vigil
