#include "core/trial_params.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

namespace vigil {
namespace {

::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

::testing::AssertionResult StartsWith(const std::string& s, const std::string& head) {
  if (s.rfind(head, 0) == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not start with \"" << head << "\"";
}

TEST(TrialParamsTest, DefaultsAreThePapers) {
  const TrialParams p;
  // PSO coefficients (paper section 2.5).
  EXPECT_EQ(p.c1, 1.0);
  EXPECT_EQ(p.c2, 2.5);
  // Sensing and finding.
  EXPECT_EQ(p.sensing_floor, -90.0);
  EXPECT_EQ(p.found_threshold, -20.0);
  // Onset uniform in [400, 600]; 2000 steps of 1 s; 0.4 m per step.
  EXPECT_EQ(p.onset_min, 400);
  EXPECT_EQ(p.onset_max, 600);
  EXPECT_EQ(p.steps, 2000);
  EXPECT_EQ(p.speed, 0.4);
  EXPECT_EQ(p.idleness_from, 250);
  // Transmitter and walls (eqs. 1-3).
  EXPECT_EQ(p.tx_power, 20.0);
  EXPECT_EQ(p.frequency, 2.4e9);
  EXPECT_EQ(p.wall_loss, 4.0);
  // SEBS as patrolling_sim ships it.
  EXPECT_EQ(p.patrol, "sebs");
  EXPECT_EQ(p.g1, 0.1);
  EXPECT_EQ(p.g2, 100.0);
  EXPECT_EQ(p.edge_min, 1.0);
  EXPECT_TRUE(p.sebs_global);
  // The defaults form a valid trial.
  const Status s = p.Validate();
  EXPECT_TRUE(s.ok()) << s.message();
  // signal() carries the physics over.
  const SignalParams sp = p.signal();
  EXPECT_EQ(sp.tx_power_dbm, 20.0);
  EXPECT_EQ(sp.frequency_hz, 2.4e9);
  EXPECT_EQ(sp.wall_loss_db, 4.0);
  EXPECT_FALSE(p.global_comm());
}

TEST(TrialParamsTest, GlobalCommIsInfiniteRange) {
  TrialParams p;
  p.comm_range = TrialParams::kGlobal;
  EXPECT_TRUE(p.global_comm());
  EXPECT_TRUE(p.Validate().ok()) << p.Validate().message();
  p.comm_range = 1e9;
  EXPECT_FALSE(p.global_comm());
}

// Applies `change` to default params and expects Validate to fail with a
// message that starts with "field: " and contains every `parts`.
void ExpectInvalid(const std::function<void(TrialParams&)>& change, const std::string& field,
                   std::vector<std::string> parts = {}) {
  TrialParams p;
  change(p);
  const Status s = p.Validate();
  ASSERT_FALSE(s.ok()) << "expected an error for " << field;
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_TRUE(StartsWith(s.message(), field + ": "));
  for (const std::string& part : parts) EXPECT_TRUE(Contains(s.message(), part));
}

TEST(TrialParamsTest, ValidateNamesTheField) {
  {
    TrialParams p;
    p.n = 12;
    p.k = 13;
    EXPECT_EQ(p.Validate().message(), "k: 13 exceeds n = 12");
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ExpectInvalid([](TrialParams& p) { p.k = -1; }, "k");
  ExpectInvalid([](TrialParams& p) { p.n = 0; p.k = 0; }, "n");
  ExpectInvalid([](TrialParams& p) { p.algorithm = "sa"; }, "algorithm", {"'sa'", "pso", "ecoli", "hcpso"});
  ExpectInvalid([](TrialParams& p) { p.stand_still = "sometimes"; }, "stand_still",
                {"'sometimes'", "alone", "outweighs", "never"});
  ExpectInvalid([](TrialParams& p) { p.ecoli_first_heading = "north"; }, "ecoli_first_heading",
                {"'north'", "estimate", "random"});
  ExpectInvalid([](TrialParams& p) { p.return_target = "home"; }, "return_target",
                {"'home'", "straight", "path"});
  ExpectInvalid([](TrialParams& p) { p.hcr_distance_weight = -0.5; }, "hcr_distance_weight", {">= 0"});
  ExpectInvalid([](TrialParams& p) { p.hpcc_distance_weight = std::numeric_limits<double>::infinity(); }, "hpcc_distance_weight", {"finite"});
  ExpectInvalid([](TrialParams& p) { p.algorithm = ""; }, "algorithm");
  ExpectInvalid([](TrialParams& p) { p.algorithm = "PSO"; }, "algorithm");  // names are exact
  ExpectInvalid([](TrialParams& p) { p.patrol = "random"; }, "patrol", {"'random'", "sebs"});
  ExpectInvalid([](TrialParams& p) { p.comm_range = 0; }, "comm_range");
  ExpectInvalid([](TrialParams& p) { p.comm_range = -4; }, "comm_range");
  ExpectInvalid([nan](TrialParams& p) { p.comm_range = nan; }, "comm_range");
  ExpectInvalid([](TrialParams& p) { p.onset_min = 500; p.onset_max = 499; }, "onset_max", {"500"});
  ExpectInvalid([](TrialParams& p) { p.onset_max = 2000; }, "onset_max");  // must come before the end
  ExpectInvalid([](TrialParams& p) { p.onset_min = -1; }, "onset_min");
  ExpectInvalid([](TrialParams& p) { p.steps = 0; }, "steps");
  ExpectInvalid([](TrialParams& p) { p.g1 = 0; }, "g1");
  ExpectInvalid([](TrialParams& p) { p.g1 = 1; }, "g1");
  ExpectInvalid([](TrialParams& p) { p.g2 = 0; }, "g2");
  ExpectInvalid([](TrialParams& p) { p.edge_min = 0; }, "edge_min");
  ExpectInvalid([](TrialParams& p) { p.speed = 0; }, "speed");
  ExpectInvalid([nan](TrialParams& p) { p.speed = nan; }, "speed");
  ExpectInvalid([inf](TrialParams& p) { p.speed = inf; }, "speed");
  ExpectInvalid([](TrialParams& p) { p.frequency = -1; }, "frequency");
  ExpectInvalid([](TrialParams& p) { p.visit_radius = 0; }, "visit_radius");
  ExpectInvalid([](TrialParams& p) { p.ecoli_step = 0; }, "ecoli_step");
  ExpectInvalid([](TrialParams& p) { p.max_velocity = 0; }, "max_velocity");
  ExpectInvalid([](TrialParams& p) { p.repulsion_radius = 0; }, "repulsion_radius");
  ExpectInvalid([](TrialParams& p) { p.c1 = -1; }, "c1");
  ExpectInvalid([](TrialParams& p) { p.c2 = -0.5; }, "c2");
  ExpectInvalid([nan](TrialParams& p) { p.inertia = nan; }, "inertia");
  ExpectInvalid([](TrialParams& p) { p.repulsion_strength = -1; }, "repulsion_strength");
  ExpectInvalid([](TrialParams& p) { p.wall_loss = -4; }, "wall_loss");
  ExpectInvalid([inf](TrialParams& p) { p.tx_power = inf; }, "tx_power");
  ExpectInvalid([nan](TrialParams& p) { p.sensing_floor = nan; }, "sensing_floor");
  ExpectInvalid([](TrialParams& p) { p.found_threshold = -95; }, "found_threshold", {"-90"});
  ExpectInvalid([nan](TrialParams& p) { p.repulsion_cutoff = nan; }, "repulsion_cutoff");
  ExpectInvalid([](TrialParams& p) { p.pso_period = 0; }, "pso_period");
  ExpectInvalid([](TrialParams& p) { p.ecoli_period = 0; }, "ecoli_period");
  ExpectInvalid([](TrialParams& p) { p.idleness_from = -1; }, "idleness_from");
  ExpectInvalid([](TrialParams& p) { p.idleness_from = 2001; }, "idleness_from");
}

TEST(TrialParamsTest, ValidateAcceptsTheEdgesOfEveryRange) {
  std::vector<std::function<void(TrialParams&)>> fine = {
      [](TrialParams& p) { p.k = 0; },
      [](TrialParams& p) { p.k = p.n; },
      [](TrialParams& p) { p.n = 1; p.k = 1; },
      [](TrialParams& p) { p.onset_min = p.onset_max = 500; },
      [](TrialParams& p) { p.onset_min = 0; p.onset_max = 0; },
      [](TrialParams& p) { p.onset_max = 1999; },
      [](TrialParams& p) { p.idleness_from = 0; },
      [](TrialParams& p) { p.idleness_from = 2000; },
      [](TrialParams& p) { p.comm_range = 1.5; },
      [](TrialParams& p) { p.c1 = 0; p.c2 = 0; p.inertia = 0; p.wall_loss = 0; },
      [](TrialParams& p) { p.found_threshold = p.sensing_floor; },
      [](TrialParams& p) { p.algorithm = "ecoli"; },
      [](TrialParams& p) { p.algorithm = "hcpso"; },
  };
  for (std::size_t i = 0; i < fine.size(); ++i) {
    TrialParams p;
    fine[i](p);
    const Status s = p.Validate();
    EXPECT_TRUE(s.ok()) << "case " << i << ": " << s.message();
  }
}

// Every field of TrialParams, as trial_params.h declares them.
const std::vector<std::string> kAllFields = {
    "map", "source", "n", "k", "algorithm", "comm_range", "pm", "seed", "steps",
    "patrol", "g1", "g2", "edge_min", "sebs_global",
    "c1", "c2", "inertia", "repulsion_strength", "repulsion_radius", "repulsion_cutoff",
    "max_velocity", "pso_min_attraction", "pso_period", "ecoli_step", "ecoli_period",
    "sensing_floor", "found_threshold", "visit_radius", "onset_min", "onset_max",
    "idleness_from", "speed", "tx_power", "frequency", "wall_loss",
    "stand_still", "ecoli_first_heading", "return_target",
    "hcr_distance_weight", "hpcc_distance_weight", "interference_distance",
    "roles", "give_up_after", "recruit_rssi", "recruit_cap", "threshold_signal", "threshold_idleness",
    "stimulus_rssi_from", "stimulus_idleness_from", "threshold_learning", "role_period"};

TEST(TrialParamsTest, InfoTableListsEveryFieldOnce) {
  std::set<std::string> names;
  for (const ParamInfo& info : TrialParamInfo()) {
    EXPECT_TRUE(names.insert(info.name).second) << "listed twice: " << info.name;
    EXPECT_NE(std::string(info.help), "") << info.name;
  }
  EXPECT_EQ(names, std::set<std::string>(kAllFields.begin(), kAllFields.end()));
}

// A value for `name` that SetTrialParam accepts and that formats differently
// from the default, found by trying one candidate of each kind.
std::string OtherValue(const std::string& name) {
  const TrialParams def;
  const std::string d = FormatTrialParam(def, name);
  std::vector<std::string> candidates;
  if (d == "true") candidates.push_back("false");
  if (d == "false") candidates.push_back("true");
  // A 64-bit seed, a double that needs 17 digits, a small integer, a word.
  for (const char* c : {"18446744073709551615", "0.30000000000000004", "7", "zz"}) candidates.push_back(c);
  for (const std::string& c : candidates) {
    TrialParams p;
    if (SetTrialParam(p, name, c).ok() && FormatTrialParam(p, name) != d) return c;
  }
  return "";
}

TEST(TrialParamsTest, FormatSetRoundTripsEveryParameter) {
  const TrialParams def;
  for (const ParamInfo& info : TrialParamInfo()) {
    const std::string name = info.name;
    // The default reads back as itself.
    {
      const std::string f = FormatTrialParam(def, name);
      TrialParams p;
      const Status s = SetTrialParam(p, name, f);
      ASSERT_TRUE(s.ok()) << name << " = '" << f << "': " << s.message();
      EXPECT_EQ(FormatTrialParam(p, name), f) << name;
    }
    // A non-default value: format -> set -> format is the identity, the set
    // changes exactly this parameter, and it sets the same value again.
    const std::string v = OtherValue(name);
    ASSERT_NE(v, "") << "no non-default value accepted for " << name;
    TrialParams w;
    ASSERT_TRUE(SetTrialParam(w, name, v).ok());
    const std::string f = FormatTrialParam(w, name);
    TrialParams p;
    const Status s = SetTrialParam(p, name, f);
    ASSERT_TRUE(s.ok()) << name << " = '" << f << "': " << s.message();
    EXPECT_EQ(FormatTrialParam(p, name), f) << name;
    EXPECT_NE(FormatTrialParam(p, name), FormatTrialParam(def, name)) << name;
    for (const ParamInfo& other : TrialParamInfo()) {
      if (other.name == name) continue;
      EXPECT_EQ(FormatTrialParam(p, other.name), FormatTrialParam(def, other.name))
          << "setting " << name << " changed " << other.name;
    }
  }
}

TEST(TrialParamsTest, DoublesRoundTripExactly) {
  for (double v : {0.1, 0.1 + 0.2, 1.0 / 3.0, 2.4e9, 1e-300, -90.0, 6.02214076e23,
                   std::nextafter(4.0, 5.0)}) {
    TrialParams p, q;
    p.inertia = v;
    p.comm_range = v > 0 ? v : 1.0;
    ASSERT_TRUE(SetTrialParam(q, "inertia", FormatTrialParam(p, "inertia")).ok());
    ASSERT_TRUE(SetTrialParam(q, "comm_range", FormatTrialParam(p, "comm_range")).ok());
    EXPECT_EQ(q.inertia, v) << FormatTrialParam(p, "inertia");
    EXPECT_EQ(q.comm_range, p.comm_range) << FormatTrialParam(p, "comm_range");
  }
  TrialParams p;
  p.inertia = 0.1;
  EXPECT_EQ(FormatTrialParam(p, "inertia"), "0.1");  // short where short reads back
  p.inertia = 0.1 + 0.2;
  EXPECT_EQ(FormatTrialParam(p, "inertia"), "0.30000000000000004");
  p.seed = std::numeric_limits<std::uint64_t>::max();
  EXPECT_EQ(FormatTrialParam(p, "seed"), "18446744073709551615");
}

TEST(TrialParamsTest, SetsTypedValues) {
  TrialParams p;
  ASSERT_TRUE(SetTrialParam(p, "n", "20").ok());
  ASSERT_TRUE(SetTrialParam(p, "k", "-3").ok());  // parsed; Validate range-checks it
  ASSERT_TRUE(SetTrialParam(p, "seed", "18446744073709551615").ok());
  ASSERT_TRUE(SetTrialParam(p, "comm_range", "2.5").ok());
  ASSERT_TRUE(SetTrialParam(p, "pm", "false").ok());
  ASSERT_TRUE(SetTrialParam(p, "algorithm", "hcpso").ok());
  ASSERT_TRUE(SetTrialParam(p, "wall_loss", "1e1").ok());
  EXPECT_EQ(p.n, 20);
  EXPECT_EQ(p.k, -3);
  EXPECT_EQ(p.seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(p.comm_range, 2.5);
  EXPECT_FALSE(p.pm);
  EXPECT_EQ(p.algorithm, "hcpso");
  EXPECT_EQ(p.wall_loss, 10.0);
  ASSERT_TRUE(SetTrialParam(p, "pm", "true").ok());
  EXPECT_TRUE(p.pm);
}

TEST(TrialParamsTest, GlobalCommRangeText) {
  TrialParams p;
  ASSERT_TRUE(SetTrialParam(p, "comm_range", "global").ok());
  EXPECT_EQ(p.comm_range, TrialParams::kGlobal);
  EXPECT_TRUE(p.global_comm());
  EXPECT_EQ(FormatTrialParam(p, "comm_range"), "global");
  ASSERT_TRUE(SetTrialParam(p, "comm_range", "8").ok());
  EXPECT_EQ(p.comm_range, 8.0);
  EXPECT_EQ(FormatTrialParam(p, "comm_range"), "8");
  // "global" is a comm range word only, and "inf" is not a way around it.
  EXPECT_FALSE(SetTrialParam(p, "speed", "global").ok());
  EXPECT_FALSE(SetTrialParam(p, "comm_range", "inf").ok());
  EXPECT_FALSE(SetTrialParam(p, "comm_range", "Global").ok());
}

void ExpectRejected(const std::string& name, const std::string& value) {
  TrialParams p;
  const Status s = SetTrialParam(p, name, value);
  ASSERT_FALSE(s.ok()) << name << " = '" << value << "' was accepted";
  EXPECT_EQ(s.code(), Status::Code::kInvalidArgument);
  EXPECT_TRUE(StartsWith(s.message(), name + ": "));
}

TEST(TrialParamsTest, BoolsAreOnlyTrueOrFalse) {
  for (const char* v : {"1", "0", "yes", "no", "True", "FALSE", "", " true", "true "}) {
    ExpectRejected("pm", v);
    ExpectRejected("sebs_global", v);
  }
}

TEST(TrialParamsTest, BadNumbersAreRejectedNamingTheParameter) {
  for (const char* v : {"", "abc", "4.5", "0x2a", "12abc", " 4", "4 ", "1e3", "99999999999"}) {
    ExpectRejected("n", v);
    ExpectRejected("steps", v);
  }
  for (const char* v : {"", "-1", "1.5", "0x2a", "18446744073709551616", "7x"}) ExpectRejected("seed", v);
  for (const char* v : {"", "abc", "nan", "inf", "-inf", "1e400", "4m", "0x2a", "4,5", "4.5.6"}) {
    ExpectRejected("inertia", v);
    ExpectRejected("comm_range", v);
  }
  TrialParams p;
  const Status s = SetTrialParam(p, "g2", "lots");
  EXPECT_TRUE(Contains(s.message(), "'lots'"));
}

TEST(TrialParamsTest, RejectedValueLeavesTheParameterUnchanged) {
  // A refused value must not be half-applied: the caller may report the
  // error and carry on with the params it had.
  struct Case {
    const char* name;
    const char* value;
  };
  for (const Case c : {Case{"n", "7x"}, Case{"steps", "12abc"}, Case{"seed", "42z"}, Case{"k", "3.5"},
                       Case{"inertia", "0.5x"}, Case{"comm_range", "2m"}, Case{"pm", "no"}}) {
    const TrialParams def;
    TrialParams p;
    ASSERT_FALSE(SetTrialParam(p, c.name, c.value).ok()) << c.name << " = " << c.value;
    EXPECT_EQ(FormatTrialParam(p, c.name), FormatTrialParam(def, c.name))
        << c.name << " was changed by the rejected value '" << c.value << "'";
  }
}

TEST(TrialParamsTest, UnknownParameterIsRejected) {
  TrialParams p;
  for (const char* name : {"bogus", "", "comm-range", "N", "Seed"}) {
    const Status s = SetTrialParam(p, name, "1");
    ASSERT_FALSE(s.ok()) << "'" << name << "' was accepted";
    EXPECT_TRUE(StartsWith(s.message(), std::string(name) + ": ")) << s.message();
    EXPECT_TRUE(Contains(s.message(), "unknown parameter"));
  }
  EXPECT_EQ(FormatTrialParam(p, "bogus"), "");
}

}  // namespace
}  // namespace vigil
