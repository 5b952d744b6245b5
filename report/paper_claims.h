// PaperClaims: the numbers York et al. state in section 3, read from
// report/paper-numbers.json, and the rule that decides whether vigil's value
// for each agrees with the paper's.
//
// A claim names what it is about (a knee, a bootstrap rate, a test between
// two distributions at a communication range, ...), the paper's number as
// printed, and the sentence it comes from. EvaluateClaim finds the same
// quantity in an AnalysisReport and applies the claim kind's rule; each rule
// is stated in words by RuleText so the report can print it. A claim about a
// test the paper ran "within one communication range" is evaluated at every
// range the data has, and agrees only if it agrees at each of them. A claim
// the data cannot answer (no bootstrap, no such range) is "n/a", never a
// silent agreement.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/analysis.h"
#include "core/status.h"

namespace vigil {

enum class ClaimKind {
  kBootstrap,     // the number of bootstrap resamples
  kKnee,          // which (algorithm, distribution) is the knee
  kKneeRate,      // how often a point is the knee over the bootstrap
  kFrontRate,     // how often a point is Pareto-optimal over the bootstrap
  kMedianChange,  // relative change of a metric's median, group against `against`, per range
  kMwU,           // Mann-Whitney U of `group` against `against`, per range
  kMwP,           // its one-sided p, per range
  kMwR,           // its rank-biserial r (the paper's sign), per range
  kSuccessRate,   // share of units that found the source
  kFisherOr,      // Fisher's sample odds ratio, `group` against `against`
  kFisherP,       // Fisher's p
};

struct PaperClaim {
  std::string id;     // unique, stable: "pm_true.knee"
  ClaimKind kind = ClaimKind::kKnee;
  std::string text;   // the number as the paper prints it: "52%", "U=72101"
  double value = 0;   // the same as a number (shares as fractions); unused for kKnee
  bool below = false; // the paper says "value < text" ("p<0.001")
  std::string where;  // "section 3, paragraph 2"
  std::string quote;  // the sentence it comes from
  std::string note;   // how the claim was matched to vigil's data, if not obvious
  // What it is about; which fields a kind needs is checked when parsing.
  bool pm = false;
  bool all_algorithms = true;  // kKnee/kKneeRate: the front over all algorithms (else `algorithm`'s own)
  std::string algorithm;
  Distribution distribution = Distribution::kAllPatrol;
  Distribution group = Distribution::kAllPatrol, against = Distribution::kAllPatrol;
  std::string metric;      // "idleness" or "ttf"
  std::string comm_range;  // kSuccessRate, kFisher*
  double n1_times_n2 = 0;  // kMwU: the paper's group-size product
};

struct PaperNumbers {
  std::string about, paper;
  std::vector<PaperClaim> claims;
};

// Parses report/paper-numbers.json (or a file shaped like it). Errors name
// the source, the claim (by index and id) and the field:
// "paper.json: claims[3] (pm_true.knee): field 'distribution': 'Patroler Skew' is not a distribution".
Result<PaperNumbers> ParsePaperNumbers(std::string_view json_text, const std::string& source);

// The copy of report/paper-numbers.json built into the binary.
std::string_view BuiltinPaperNumbersJson();

enum class Verdict { kAgrees, kDiffers, kNotAvailable };
const char* VerdictName(Verdict v);  // "agrees", "differs", "n/a"

// One place a claim was checked: a communication range for the per-range
// kinds, "" otherwise.
// `number` is the value as a number, in the claim's own terms (shares as
// fractions, p one-sided where the claim's test is, U of the claim's first
// group), NaN for a knee or when there is none; `pairs` is n1 n2 of a U.
struct ClaimCase {
  std::string comm_range;
  std::string value;  // vigil's value, formatted like the paper's
  Verdict verdict = Verdict::kNotAvailable;
  double number = std::numeric_limits<double>::quiet_NaN();
  double pairs = 0;
};

struct ClaimResult {
  Verdict verdict = Verdict::kNotAvailable;  // agrees only if every case agrees
  std::string value;                         // every case's value in one line
  std::vector<ClaimCase> cases;
};

ClaimResult EvaluateClaim(const PaperClaim& claim, const AnalysisReport& report);

// The rule of a kind, in a sentence, for the report.
std::string RuleText(ClaimKind kind);
const char* ClaimKindName(ClaimKind kind);  // as in the JSON: "knee_rate"

// "All Patrol", "Patrol Skew", "50/50", "Search Skew", "All Search".
std::optional<Distribution> DistributionFromName(std::string_view name);

}  // namespace vigil
