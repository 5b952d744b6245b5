#include "report/paper_claims.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

namespace vigil {
namespace {

using D = Distribution;

::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

PaperClaim ParseOne(const nlohmann::json& claim) {
  nlohmann::json doc = {{"claims", {claim}}};
  auto p = ParsePaperNumbers(doc.dump(), "t.json");
  EXPECT_TRUE(p.ok()) << p.status().message();
  return p.ok() ? p->claims.at(0) : PaperClaim{};
}

nlohmann::json Claim(const std::string& kind) {
  return {{"id", "c"}, {"kind", kind}, {"text", "x"}, {"where", "section 3"}, {"quote", "q"}};
}

ParetoPoint Point(const std::string& alg, D d, bool pm, double knee_rate, bool knee = false) {
  ParetoPoint p;
  p.algorithm = alg;
  p.distribution = d;
  p.pm = pm;
  p.knee = knee;
  p.knee_rate = knee_rate;
  return p;
}

TEST(PaperClaimsTest, TheBuiltInNumbersParseAndQuoteTheirSentence) {
  auto p = ParsePaperNumbers(BuiltinPaperNumbersJson(), "builtin");
  ASSERT_TRUE(p.ok()) << p.status().message();
  // Section 3 states 34 numbers (with the bootstrap's 10,000); every one has
  // its sentence, and the sentence holds the number as printed (the knees
  // are names, in the paper's words, so only the numbers are checked).
  EXPECT_EQ(p->claims.size(), 34u);
  std::set<std::string> kinds;
  for (const PaperClaim& c : p->claims) {
    EXPECT_FALSE(c.quote.empty()) << c.id;
    EXPECT_TRUE(Contains(c.where, "section 3")) << c.id;
    kinds.insert(ClaimKindName(c.kind));
    if (c.kind != ClaimKind::kKnee && c.kind != ClaimKind::kMedianChange) {
      EXPECT_TRUE(Contains(c.quote, c.text)) << c.id;
    }
  }
  EXPECT_EQ(kinds.size(), 11u);  // every kind is used
}

TEST(PaperClaimsTest, BadClaimsAreRefusedNamingTheClaimAndTheField) {
  auto err = [](nlohmann::json claim) {
    nlohmann::json doc = {{"claims", {claim}}};
    auto p = ParsePaperNumbers(doc.dump(), "paper.json");
    EXPECT_FALSE(p.ok());
    return p.ok() ? std::string() : p.status().message();
  };
  nlohmann::json c = Claim("knee_rate");
  c.update({{"pm", true}, {"scope", "all"}, {"algorithm", "hcpso"}, {"distribution", "Patroler Skew"}, {"value", 0.5}});
  EXPECT_TRUE(Contains(err(c), "paper.json: claims[0] (c): field 'distribution': 'Patroler Skew' is not a distribution"));
  c["distribution"] = "Patrol Skew";
  c.erase("value");
  EXPECT_TRUE(Contains(err(c), "field 'value': must be a number"));
  EXPECT_TRUE(Contains(err(Claim("knees")), "field 'kind': 'knees' is not a claim kind"));
  nlohmann::json no_quote = Claim("bootstrap");
  no_quote.erase("quote");
  EXPECT_TRUE(Contains(err(no_quote), "field 'quote': must be a non-empty string"));
  nlohmann::json mw = Claim("mw_u");
  mw.update({{"pm", true}, {"algorithm", "hcpso"}, {"metric", "ttf"}, {"group", "Search Skew"},
             {"against", "50/50"}, {"value", 1}});
  EXPECT_TRUE(Contains(err(mw), "field 'n1_times_n2'"));
  nlohmann::json b = Claim("bootstrap");
  b["value"] = 10000;
  nlohmann::json twice = {{"claims", {b, b}}};
  auto p = ParsePaperNumbers(twice.dump(), "paper.json");
  ASSERT_FALSE(p.ok());
  EXPECT_TRUE(Contains(p.status().message(), "claims[1] (c): field 'id': 'c' is used twice"));
  EXPECT_TRUE(Contains(ParsePaperNumbers("{", "paper.json").status().message(), "paper.json: not valid JSON"));
}

TEST(PaperClaimsTest, AKneeAgreesOnlyWhenItIsTheSameConfiguration) {
  AnalysisReport r;
  r.points = {Point("hcpso", D::kPatrolSkew, true, 0.2), Point("hcpso", D::kSearchSkew, true, 0.8, true)};
  nlohmann::json c = Claim("knee");
  c.update({{"pm", true}, {"scope", "all"}, {"algorithm", "hcpso"}, {"distribution", "Patrol Skew"}});
  ClaimResult res = EvaluateClaim(ParseOne(c), r);
  EXPECT_EQ(res.verdict, Verdict::kDiffers);
  EXPECT_EQ(res.value, "HC-PSO Search Skew");
  EXPECT_TRUE(std::isnan(res.cases[0].number));  // a knee has no number
  c["distribution"] = "Search Skew";
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kAgrees);
  c["pm"] = false;  // no PM false points: nothing to compare
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kNotAvailable);
}

TEST(PaperClaimsTest, ARateAgreesWithinTenPointsAndIsNotAvailableWithoutABootstrap) {
  AnalysisReport r;
  r.bootstrap = 100;
  r.points = {Point("hcpso", D::kPatrolSkew, true, 0.61)};
  nlohmann::json c = Claim("knee_rate");
  c.update({{"pm", true}, {"scope", "all"}, {"algorithm", "hcpso"}, {"distribution", "Patrol Skew"}, {"value", 0.52}});
  ClaimResult res = EvaluateClaim(ParseOne(c), r);
  EXPECT_EQ(res.verdict, Verdict::kAgrees);
  EXPECT_EQ(res.value, "61.0%");
  EXPECT_DOUBLE_EQ(res.cases[0].number, 0.61);
  r.points[0].knee_rate = 0.63;
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kDiffers);
  r.bootstrap = 0;
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kNotAvailable);
}

// The paper's U is of Search Skew, its r = 1 - 2U/(n1 n2); vigil's test has
// the group with fewer searchers (50/50) first. 945 x 180 = 170,100 pairs.
RankTest HalfVsSkew(const std::string& range, double u_of_half, double p) {
  RankTest t;
  t.metric = "ttf";
  t.algorithm = "hcpso";
  t.pm = true;
  t.comm_range = range;
  t.group1 = D::kHalf;
  t.group2 = D::kSearchSkew;
  t.result.n1 = 180;
  t.result.n2 = 945;
  t.result.u1 = u_of_half;
  t.result.p = p;
  return t;
}

TEST(PaperClaimsTest, MannWhitneyNumbersAreReadInThePapersOrientationAtEveryRange) {
  AnalysisReport r;
  r.range_rank_tests = {HalfVsSkew("2.5", 170100 - 72101, 0.0008)};
  nlohmann::json c = Claim("mw_u");
  c.update({{"pm", true}, {"algorithm", "hcpso"}, {"metric", "ttf"}, {"group", "Search Skew"}, {"against", "50/50"},
            {"value", 72101}, {"n1_times_n2", 170100}});
  ClaimResult u = EvaluateClaim(ParseOne(c), r);
  EXPECT_EQ(u.verdict, Verdict::kAgrees) << u.value;
  EXPECT_TRUE(Contains(u.value, "2.5 m: U=72101.0"));
  EXPECT_DOUBLE_EQ(u.cases[0].number, 72101);
  EXPECT_DOUBLE_EQ(u.cases[0].pairs, 170100);
  c["kind"] = "mw_r";
  c["value"] = 0.152;
  ClaimResult rr = EvaluateClaim(ParseOne(c), r);
  EXPECT_EQ(rr.verdict, Verdict::kAgrees) << rr.value;
  EXPECT_TRUE(Contains(rr.value, "r=0.152"));
  EXPECT_NEAR(rr.cases[0].number, 1 - 2 * 72101.0 / 170100, 1e-12);
  c["kind"] = "mw_p";
  c["value"] = 0.001;
  c["bound"] = "below";
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kAgrees);  // one-sided 0.0004
  EXPECT_DOUBLE_EQ(EvaluateClaim(ParseOne(c), r).cases[0].number, 0.0004);
  r.range_rank_tests[0].result.p = 0.004;                               // one-sided 0.002: not below 0.001
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kDiffers);

  // A second range where Search Skew is the slower group: r has the other
  // sign there, so the claim no longer agrees at every range.
  r.range_rank_tests.push_back(HalfVsSkew("global", 72101, 0.0008));
  c["kind"] = "mw_r";
  c["value"] = 0.152;
  c.erase("bound");
  ClaimResult two = EvaluateClaim(ParseOne(c), r);
  EXPECT_EQ(two.verdict, Verdict::kDiffers);
  ASSERT_EQ(two.cases.size(), 2u);
  EXPECT_EQ(two.cases[1].value, "r=-0.152");
  EXPECT_TRUE(Contains(two.value, "agrees at 1 of 2 ranges"));
  // Group sizes other than the paper's: U is not comparable however close.
  c["kind"] = "mw_u";
  c["value"] = 72101;
  r.range_rank_tests = {HalfVsSkew("2.5", 170100 - 72101, 0.0008)};
  r.range_rank_tests[0].result.n1 = 181;
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kDiffers);
}

TEST(PaperClaimsTest, FisherOddsRatioIsOfTheClaimsFirstGroupWithinAFactorOfTwo) {
  AnalysisReport r;
  SuccessTest t;
  t.algorithm = "pso";
  t.pm = true;
  t.comm_range = "2.5";
  t.group1 = D::kSearchSkew;
  t.group2 = D::kAllSearch;
  t.result.odds_ratio = 60.0;
  t.result.p = 1e-9;
  r.success_tests = {t};
  nlohmann::json c = Claim("fisher_or");
  c.update({{"pm", true}, {"algorithm", "pso"}, {"comm_range", "2.5"}, {"group", "Search Skew"},
            {"against", "All Search"}, {"value", 31.7}});
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kAgrees);  // 60 / 31.7 < 2
  r.success_tests[0].result.odds_ratio = 98.8;
  ClaimResult far = EvaluateClaim(ParseOne(c), r);
  EXPECT_EQ(far.verdict, Verdict::kDiffers);
  EXPECT_EQ(far.value, "OR=98.8");
  EXPECT_DOUBLE_EQ(far.cases[0].number, 98.8);
  // The same test stored the other way round reads as the inverse.
  c["group"] = "All Search";
  c["against"] = "Search Skew";
  c["value"] = 1 / 98.8;
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kAgrees);
  c["comm_range"] = "1.5";
  EXPECT_EQ(EvaluateClaim(ParseOne(c), r).verdict, Verdict::kNotAvailable);
}

}  // namespace
}  // namespace vigil
