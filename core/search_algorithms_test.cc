// The search algorithms, one update at a time: ECOLI's tumble frequencies,
// PSO's velocity update and charged repulsion, and HC-PSO's split between
// them. Random draws are reproduced from identically seeded Rngs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "core/random.h"
#include "core/search_algorithm.h"
#include "core/trial_params.h"

namespace vigil {
namespace {

constexpr double kPi = std::numbers::pi;

// a - b as an angle in (-pi, pi].
double AngleDiff(double a, double b) {
  double d = std::remainder(a - b, 2 * kPi);
  if (d <= -kPi) d += 2 * kPi;
  return d;
}

double Heading(Point from, Point to) { return std::atan2(to.y - from.y, to.x - from.x); }
double Dist(Point a, Point b) { return std::hypot(a.x - b.x, a.y - b.y); }

// ---------------------------------------------------------------- registry

TEST(SearchRegistryTest, FindsTheThreeAlgorithms) {
  for (const char* name : {"pso", "ecoli", "hcpso"}) EXPECT_NE(FindSearchAlgorithm(name), nullptr) << name;
  EXPECT_EQ(FindSearchAlgorithm("sa"), nullptr);
  EXPECT_EQ(FindSearchAlgorithm(""), nullptr);
  EXPECT_EQ(FindSearchAlgorithm("PSO"), nullptr);
  EXPECT_NE(FindSearchAlgorithm("pso"), FindSearchAlgorithm("ecoli"));
  EXPECT_NE(FindSearchAlgorithm("pso"), FindSearchAlgorithm("hcpso"));
  const std::string names = SearchAlgorithmNames();
  for (const char* name : {"pso", "ecoli", "hcpso"}) EXPECT_NE(names.find(name), std::string::npos) << names;
}

TEST(SearchRegistryTest, PeriodsComeFromTheParams) {
  TrialParams p;
  p.pso_period = 7;
  p.ecoli_period = 3;
  EXPECT_EQ(FindSearchAlgorithm("pso")->period(p), 7);
  EXPECT_EQ(FindSearchAlgorithm("ecoli")->period(p), 3);
  EXPECT_EQ(FindSearchAlgorithm("hcpso")->period(p), 7);  // PSO's update period
}

// ------------------------------------------------------------------- ECOLI

struct EcoliCase {
  TrialParams params;
  Point x{3.0, 4.0};
  SearchView View(double reading) const {
    SearchView v;
    v.position = x;
    v.reading = reading;
    v.own_best = {x, -50};
    v.known_best = {{x.x + 6, x.y - 2}, -45};
    v.params = &params;
    return v;
  }
};

// Counts the turns (relative to `base`) over `draws` updates, each from a
// fresh memory with the given heading and last reading, and checks each
// update against the draw an identically seeded Rng predicts.
struct TurnCounts {
  int plus45 = 0, minus45 = 0, straight = 0, other = 0;
};

TurnCounts CountTurns(const EcoliCase& c, double reading, double last, bool reverse_expected, int draws) {
  const double h0 = 0.3;
  const double base = h0 + (reverse_expected ? kPi : 0.0);
  Rng rng(2024), predict(2024);
  TurnCounts t;
  for (int i = 0; i < draws; ++i) {
    SearchMemory m;
    m.has_heading = true;
    m.heading = h0;
    m.last_reading = last;
    const Proposal prop = ProposeEcoli(c.View(reading), m, rng);
    EXPECT_FALSE(prop.stay);
    // One uniform per update: < 0.25 turns +45, < 0.5 turns -45.
    const double u = predict.Uniform();
    const double want = base + (u < 0.25 ? kPi / 4 : u < 0.5 ? -kPi / 4 : 0.0);
    EXPECT_NEAR(AngleDiff(m.heading, want), 0.0, 1e-9);
    EXPECT_GE(m.heading, -kPi);
    EXPECT_LE(m.heading, kPi);
    // The goal is ecoli_step metres ahead along the new heading.
    EXPECT_NEAR(Dist(prop.goal, c.x), c.params.ecoli_step, 1e-9);
    EXPECT_NEAR(AngleDiff(Heading(c.x, prop.goal), m.heading), 0.0, 1e-9);
    const double d = AngleDiff(m.heading, base);
    if (std::abs(d - kPi / 4) < 1e-9) {
      ++t.plus45;
    } else if (std::abs(d + kPi / 4) < 1e-9) {
      ++t.minus45;
    } else if (std::abs(d) < 1e-9) {
      ++t.straight;
    } else {
      ++t.other;
    }
  }
  return t;
}

void ExpectTumbleFrequencies(const TurnCounts& t, int draws) {
  EXPECT_EQ(t.other, 0);
  EXPECT_NEAR(t.plus45 / static_cast<double>(draws), 0.25, 0.02);
  EXPECT_NEAR(t.minus45 / static_cast<double>(draws), 0.25, 0.02);
  EXPECT_NEAR(t.straight / static_cast<double>(draws), 0.5, 0.02);
}

TEST(EcoliTest, WorseReadingReversesThenTumbles) {
  EcoliCase c;
  const int draws = 20000;
  const TurnCounts t = CountTurns(c, -60, -50, /*reverse_expected=*/true, draws);
  ExpectTumbleFrequencies(t, draws);
}

TEST(EcoliTest, LosingTheSignalCountsAsWorse) {
  EcoliCase c;
  const TurnCounts t = CountTurns(c, kNoReading, -70, true, 4000);
  ExpectTumbleFrequencies(t, 4000);
}

TEST(EcoliTest, EqualOrBetterReadingCarriesOn) {
  EcoliCase c;
  const int draws = 20000;
  ExpectTumbleFrequencies(CountTurns(c, -50, -50, false, draws), draws);  // equal
  ExpectTumbleFrequencies(CountTurns(c, -40, -50, false, draws), draws);  // better
  // Still nothing sensed: not worse.
  ExpectTumbleFrequencies(CountTurns(c, kNoReading, kNoReading, false, 4000), 4000);
}

TEST(EcoliTest, StepLengthIsEcoliStep) {
  EcoliCase c;
  c.params.ecoli_step = 3.5;
  const TurnCounts t = CountTurns(c, -60, -50, true, 400);
  EXPECT_EQ(t.other, 0);
}

TEST(EcoliTest, FirstHeadingPointsAtTheKnownBest) {
  EcoliCase c;
  const SearchView v = c.View(-60);
  const double toward = Heading(c.x, v.known_best.position);
  Rng rng(8), predict(8);
  TurnCounts t;
  const int draws = 8000;
  for (int i = 0; i < draws; ++i) {
    SearchMemory m;  // no heading yet; last_reading -inf
    m.last_reading = -10;  // even a "worse" reading does not reverse the first heading
    const Proposal prop = ProposeEcoli(v, m, rng);
    EXPECT_TRUE(m.has_heading);
    const double u = predict.Uniform();  // only the tumble is drawn
    const double want = toward + (u < 0.25 ? kPi / 4 : u < 0.5 ? -kPi / 4 : 0.0);
    EXPECT_NEAR(AngleDiff(m.heading, want), 0.0, 1e-9);
    EXPECT_NEAR(Dist(prop.goal, c.x), c.params.ecoli_step, 1e-9);
    const double d = AngleDiff(m.heading, toward);
    if (std::abs(d - kPi / 4) < 1e-9) {
      ++t.plus45;
    } else if (std::abs(d + kPi / 4) < 1e-9) {
      ++t.minus45;
    } else if (std::abs(d) < 1e-9) {
      ++t.straight;
    } else {
      ++t.other;
    }
  }
  ExpectTumbleFrequencies(t, draws);
}

TEST(EcoliTest, FirstHeadingOnTheBestFollowsTheVelocityElseIsRandom) {
  EcoliCase c;
  SearchView v = c.View(-45);
  v.known_best.position = c.x;  // standing on it
  {
    SearchMemory m;
    m.velocity = {0.0, -2.0};  // heading south (-pi/2)
    Rng rng(1), predict(1);
    ProposeEcoli(v, m, rng);
    const double u = predict.Uniform();
    const double want = -kPi / 2 + (u < 0.25 ? kPi / 4 : u < 0.5 ? -kPi / 4 : 0.0);
    EXPECT_NEAR(AngleDiff(m.heading, want), 0.0, 1e-9);
  }
  // No velocity either: a uniform random heading, then the tumble.
  Rng rng(2), predict(2);
  int quadrant[4] = {0, 0, 0, 0};
  const int draws = 8000;
  for (int i = 0; i < draws; ++i) {
    SearchMemory m;
    ProposeEcoli(v, m, rng);
    const double h = 2 * kPi * predict.Uniform();
    const double u = predict.Uniform();
    const double want = h + (u < 0.25 ? kPi / 4 : u < 0.5 ? -kPi / 4 : 0.0);
    ASSERT_NEAR(AngleDiff(m.heading, want), 0.0, 1e-9);
    const double a = m.heading < 0 ? m.heading + 2 * kPi : m.heading;
    ++quadrant[std::min(3, static_cast<int>(a / (kPi / 2)))];
  }
  for (int q : quadrant) EXPECT_NEAR(q / static_cast<double>(draws), 0.25, 0.03);
}

TEST(EcoliTest, FirstHeadingRandomIgnoresTheEstimate) {
  EcoliCase c;
  c.params.ecoli_first_heading = "random";
  const SearchView v = c.View(-60);  // the known best is 6 m east, 2 m south
  Rng rng(3), predict(3);
  int quadrant[4] = {0, 0, 0, 0};
  const int draws = 8000;
  for (int i = 0; i < draws; ++i) {
    SearchMemory m;
    ProposeEcoli(v, m, rng);
    const double h = 2 * kPi * predict.Uniform();
    const double u = predict.Uniform();
    const double want = h + (u < 0.25 ? kPi / 4 : u < 0.5 ? -kPi / 4 : 0.0);
    ASSERT_NEAR(AngleDiff(m.heading, want), 0.0, 1e-9);
    const double a = m.heading < 0 ? m.heading + 2 * kPi : m.heading;
    ++quadrant[std::min(3, static_cast<int>(a / (kPi / 2)))];
  }
  for (int q : quadrant) EXPECT_NEAR(q / static_cast<double>(draws), 0.25, 0.03);
}

// --------------------------------------------------------------------- PSO

struct PsoCase {
  TrialParams params;
  Point x{10.0, 5.0};
  // A view holds its neighbours by reference (a span); the case keeps a
  // copy of every list it was given, so that `View({{...}})` of a
  // temporary stays valid as long as the case (ASan caught ProposePso
  // reading a temporary's freed vector).
  SearchView View(const std::vector<Point>& neighbours, double own_rssi = -60) const {
    const std::vector<Point>& kept = lists.emplace_back(neighbours);
    SearchView v;
    v.position = x;
    v.reading = -62;
    v.own_best = {{x.x - 1.5, x.y + 2.0}, own_rssi};
    v.known_best = {{x.x + 4.0, x.y - 3.0}, -40};
    v.neighbours = kept;
    v.params = &params;
    return v;
  }
  mutable std::deque<std::vector<Point>> lists;  // a deque: earlier lists never move
};

TEST(PsoTest, VelocityIsTheStandardUpdate) {
  PsoCase c;
  c.params.max_velocity = 1000;  // no clamp
  const SearchView v = c.View({});
  Rng rng(31), predict(31);
  SearchMemory m;
  m.velocity = {0.3, -0.2};
  for (int i = 0; i < 200; ++i) {
    const Point v0 = m.velocity;
    const Proposal prop = ProposePso(v, m, rng);
    // The draws, in the code's order: r1x, r1y, r2x, r2y.
    const double r1x = predict.Uniform(), r1y = predict.Uniform();
    const double r2x = predict.Uniform(), r2y = predict.Uniform();
    const Point pb = v.own_best.position, gb = v.known_best.position;
    const Point want{0.7 * v0.x + 1.0 * r1x * (pb.x - c.x.x) + 2.5 * r2x * (gb.x - c.x.x),
                     0.7 * v0.y + 1.0 * r1y * (pb.y - c.x.y) + 2.5 * r2y * (gb.y - c.x.y)};
    ASSERT_FALSE(prop.stay);
    ASSERT_NEAR(m.velocity.x, want.x, 1e-12);
    ASSERT_NEAR(m.velocity.y, want.y, 1e-12);
    ASSERT_NEAR(prop.goal.x, c.x.x + want.x, 1e-12);
    ASSERT_NEAR(prop.goal.y, c.x.y + want.y, 1e-12);
  }
}

TEST(PsoTest, CoefficientsComeFromTheParams) {
  PsoCase c;
  c.params.max_velocity = 1000;
  c.params.inertia = 0.5;
  c.params.c1 = 2.0;
  c.params.c2 = 0.0;  // no social pull
  const SearchView v = c.View({});
  Rng rng(4), predict(4);
  SearchMemory m;
  m.velocity = {1.0, 1.0};
  ProposePso(v, m, rng);
  const double r1x = predict.Uniform(), r1y = predict.Uniform();
  EXPECT_NEAR(m.velocity.x, 0.5 + 2.0 * r1x * -1.5, 1e-12);
  EXPECT_NEAR(m.velocity.y, 0.5 + 2.0 * r1y * 2.0, 1e-12);
}

TEST(PsoTest, NoOwnReadingMeansNoCognitivePull) {
  PsoCase c;
  c.params.max_velocity = 1000;
  SearchView v = c.View({});
  v.own_best = {};  // heard of the emitter, never sensed it: pbest = x
  v.reading = kNoReading;
  Rng rng(9), predict(9);
  SearchMemory m;
  ProposePso(v, m, rng);
  predict.Uniform();
  predict.Uniform();
  const double r2x = predict.Uniform(), r2y = predict.Uniform();
  EXPECT_NEAR(m.velocity.x, 2.5 * r2x * 4.0, 1e-12);
  EXPECT_NEAR(m.velocity.y, 2.5 * r2y * -3.0, 1e-12);
}

TEST(PsoTest, StepIsClampedToMaxVelocity) {
  PsoCase c;
  c.params.max_velocity = 0.5;
  const SearchView v = c.View({});
  Rng rng(12), predict(12);
  for (int i = 0; i < 100; ++i) {
    SearchMemory m;
    m.velocity = {3.0, 4.0};  // inertia alone gives |0.7 * (3, 4)| = 3.5 > 0.5
    const Proposal prop = ProposePso(v, m, rng);
    const double r1x = predict.Uniform(), r1y = predict.Uniform();
    const double r2x = predict.Uniform(), r2y = predict.Uniform();
    const Point raw{0.7 * 3.0 + r1x * -1.5 + 2.5 * r2x * 4.0, 0.7 * 4.0 + r1y * 2.0 + 2.5 * r2y * -3.0};
    const double len = std::hypot(raw.x, raw.y);
    ASSERT_GT(len, 0.5);
    EXPECT_NEAR(Dist(prop.goal, c.x), 0.5, 1e-12);
    EXPECT_NEAR(m.velocity.x, raw.x * 0.5 / len, 1e-12);  // same direction, clamped length
    EXPECT_NEAR(m.velocity.y, raw.y * 0.5 / len, 1e-12);
    EXPECT_NEAR(std::hypot(m.velocity.x, m.velocity.y), 0.5, 1e-12);
  }
}

// With c1 = c2 = 0 and inertia 1 the attraction is exactly the memory's
// velocity (1.5, 0), so the repulsion can be read off the goal.
struct RepulsionCase : PsoCase {
  RepulsionCase() {
    params.c1 = 0;
    params.c2 = 0;
    params.inertia = 1;
    params.max_velocity = 10;
    params.repulsion_strength = 1;
    params.repulsion_radius = 2;
    params.repulsion_cutoff = -30;
  }
  Proposal Run(const std::vector<Point>& neighbours, double own_rssi = -60, Point v0 = {1.5, 0},
               SearchMemory* out = nullptr) const {
    SearchMemory m;
    m.velocity = v0;
    Rng rng(1);
    const Proposal p = ProposePso(View(neighbours, own_rssi), m, rng);
    if (out) *out = m;
    return p;
  }
};

TEST(PsoTest, RepulsionFallsLinearlyAndPointsAway) {
  RepulsionCase c;
  const Point x = c.x;
  // A neighbour 0.5 m south: magnitude 1 * (1 - 0.5/2) = 0.75, northwards.
  Proposal p = c.Run({{x.x, x.y - 0.5}});
  EXPECT_FALSE(p.stay);
  EXPECT_NEAR(p.goal.x, x.x + 1.5, 1e-12);
  EXPECT_NEAR(p.goal.y, x.y + 0.75, 1e-12);
  // Plus one 1 m east: 0.5 westwards; the two add up.
  p = c.Run({{x.x, x.y - 0.5}, {x.x + 1.0, x.y}});
  EXPECT_NEAR(p.goal.x, x.x + 1.5 - 0.5, 1e-12);
  EXPECT_NEAR(p.goal.y, x.y + 0.75, 1e-12);
  // Diagonal: 1 m away at 45 degrees north-east -> 0.5 towards south-west.
  const double s = std::sqrt(0.5);
  p = c.Run({{x.x + s, x.y + s}});
  EXPECT_NEAR(p.goal.x, x.x + 1.5 - 0.5 * s, 1e-12);
  EXPECT_NEAR(p.goal.y, x.y - 0.5 * s, 1e-12);
  // Strength and radius scale it: s = 2, R = 4, d = 2 -> 2 * (1 - 1/2) = 1.
  RepulsionCase d;
  d.params.repulsion_strength = 2;
  d.params.repulsion_radius = 4;
  p = d.Run({{x.x - 2.0, x.y}});
  EXPECT_NEAR(p.goal.x, x.x + 1.5 + 1.0, 1e-12);
  EXPECT_NEAR(p.goal.y, x.y, 1e-12);
}

TEST(PsoTest, NoRepulsionBeyondTheRadiusOrOnTop) {
  RepulsionCase c;
  const Point x = c.x;
  for (const Point n : {Point{x.x, x.y + 2.5}, Point{x.x + 2.0, x.y}, Point{x.x, x.y}}) {
    const Proposal p = c.Run({n});
    EXPECT_FALSE(p.stay);
    EXPECT_NEAR(p.goal.x, x.x + 1.5, 1e-12) << n.x << "," << n.y;
    EXPECT_NEAR(p.goal.y, x.y, 1e-12) << n.x << "," << n.y;
  }
}

TEST(PsoTest, NoRepulsionOnceAStrongSignalIsSensed) {
  RepulsionCase c;
  const Point x = c.x;
  const std::vector<Point> close = {{x.x, x.y - 0.5}};
  // At the cutoff (-30 dBm) and above: none.
  for (double rssi : {-30.0, -25.0}) {
    const Proposal p = c.Run(close, rssi);
    EXPECT_NEAR(p.goal.x, x.x + 1.5, 1e-12) << rssi;
    EXPECT_NEAR(p.goal.y, x.y, 1e-12) << rssi;
  }
  // Just below it: repelled.
  const Proposal p = c.Run(close, -30.5);
  EXPECT_NEAR(p.goal.y, x.y + 0.75, 1e-12);
  // Never sensed (own_best invalid): repelled.
  SearchMemory m;
  m.velocity = {1.5, 0};
  Rng rng(1);
  SearchView v = c.View(close);
  v.own_best = {};
  const Proposal q = ProposePso(v, m, rng);
  EXPECT_NEAR(q.goal.y, x.y + 0.75, 1e-12);
}

TEST(PsoTest, RepulsionAloneMeansStandingStill) {
  RepulsionCase c;
  const Point x = c.x;
  // 0.2 m away, repulsion 0.9 against a pull |v| = 0.5: the swarm still
  // pulls, so the repulsion only deflects the goal (x + v + rep).
  SearchMemory m;
  Proposal p = c.Run({{x.x + 0.2, x.y}}, -60, {0.5, 0}, &m);
  EXPECT_FALSE(p.stay);
  EXPECT_NEAR(p.goal.x, x.x + 0.5 - 0.9, 1e-12);
  // No pull at all (v = 0) and a neighbour in range: the goal would come
  // from repulsion alone, so the robot stands still and loses its velocity.
  p = c.Run({{x.x, x.y - 1.0}}, -60, {0, 0}, &m);
  EXPECT_TRUE(p.stay);
  EXPECT_EQ(p.goal, x);
  EXPECT_EQ(m.velocity, (Point{0, 0}));
  // A pull below pso_min_attraction (default 1 cm per update) counts as none.
  p = c.Run({{x.x, x.y - 1.0}}, -60, {0.005, 0}, &m);
  EXPECT_TRUE(p.stay);
  // ... one above it does not.
  p = c.Run({{x.x, x.y - 1.0}}, -60, {0.02, 0}, &m);
  EXPECT_FALSE(p.stay);
  // No neighbour and no attraction: not a repulsion goal.
  p = c.Run({}, -60, {0, 0}, &m);
  EXPECT_FALSE(p.stay);
  EXPECT_EQ(p.goal, x);
}

TEST(PsoTest, StandStillOutweighsStandsWheneverRepulsionIsStronger) {
  RepulsionCase c;
  c.params.stand_still = "outweighs";
  const Point x = c.x;
  SearchMemory m;
  // Repulsion 0.9 against a pull of 0.5: under "alone" the goal is deflected
  // (see above); under "outweighs" the robot stands still.
  Proposal p = c.Run({{x.x + 0.2, x.y}}, -60, {0.5, 0}, &m);
  EXPECT_TRUE(p.stay);
  EXPECT_EQ(p.goal, x);
  EXPECT_EQ(m.velocity, (Point{0, 0}));
  // Repulsion 0.5 (1 m away) against a pull of 1.5: the pull wins, x + v + rep.
  p = c.Run({{x.x, x.y - 1.0}}, -60, {1.5, 0}, &m);
  EXPECT_FALSE(p.stay);
  EXPECT_NEAR(p.goal.x, x.x + 1.5, 1e-12);
  EXPECT_NEAR(p.goal.y, x.y + 0.5, 1e-12);
}

TEST(PsoTest, StandStillNeverLetsRepulsionMoveARobotWithNoPull) {
  RepulsionCase c;
  c.params.stand_still = "never";
  const Point x = c.x;
  SearchMemory m;
  // No pull, a neighbour 1 m south: pushed 0.5 m north instead of standing.
  const Proposal p = c.Run({{x.x, x.y - 1.0}}, -60, {0, 0}, &m);
  EXPECT_FALSE(p.stay);
  EXPECT_NEAR(p.goal.x, x.x, 1e-12);
  EXPECT_NEAR(p.goal.y, x.y + 0.5, 1e-12);
}

TEST(PsoTest, RepulsionIsIncludedInTheClamp) {
  RepulsionCase c;
  c.params.max_velocity = 1.0;
  const Point x = c.x;
  SearchMemory m;
  const Proposal p = c.Run({{x.x, x.y - 0.5}}, -60, {1.5, 0}, &m);
  // (1.5, 0.75) clamped to length 1.
  const double len = std::hypot(1.5, 0.75);
  EXPECT_NEAR(p.goal.x, x.x + 1.5 / len, 1e-12);
  EXPECT_NEAR(p.goal.y, x.y + 0.75 / len, 1e-12);
  EXPECT_NEAR(m.velocity.x, 1.5 / len, 1e-12);
}

// ------------------------------------------------------------------ HC-PSO

void ExpectSameAs(const SearchView& v, const SearchMemory& m0,
                  Proposal (*reference)(const SearchView&, SearchMemory&, Rng&)) {
  const SearchAlgorithm* hc = FindSearchAlgorithm("hcpso");
  ASSERT_NE(hc, nullptr);
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    Rng a(seed), b(seed);
    SearchMemory ma = m0, mb = m0;
    const Proposal pa = hc->Propose(v, ma, a);
    const Proposal pb = reference(v, mb, b);
    EXPECT_EQ(pa.goal, pb.goal);
    EXPECT_EQ(pa.stay, pb.stay);
    EXPECT_EQ(ma.velocity, mb.velocity);
    EXPECT_EQ(ma.has_heading, mb.has_heading);
    EXPECT_EQ(ma.heading, mb.heading);
    EXPECT_EQ(a.Next(), b.Next());  // the same number of draws
  }
}

TEST(HcPsoTest, HolderOfTheBestSearchesByEcoli) {
  PsoCase c;
  SearchMemory m;
  m.velocity = {0.4, 0.1};
  m.has_heading = true;
  m.heading = 1.0;
  m.last_reading = -45;
  // Own best equal to the best known: it holds it.
  SearchView v = c.View({{c.x.x + 0.5, c.x.y}});
  v.own_best = v.known_best;
  v.reading = -50;
  ExpectSameAs(v, m, &ProposeEcoli);
  // Own best better than anything heard (known_best is at least own_best in
  // a trial; here the view says so directly).
  v.own_best.rssi = -35;
  ExpectSameAs(v, m, &ProposeEcoli);
  // A first ECOLI update too (no heading yet).
  SearchMemory fresh;
  fresh.velocity = {0.4, 0.1};
  ExpectSameAs(v, fresh, &ProposeEcoli);
}

TEST(HcPsoTest, OthersSearchByPso) {
  PsoCase c;
  SearchMemory m;
  m.velocity = {0.4, 0.1};
  // Own best -60 < known best -40: PSO, neighbours and all.
  const SearchView v = c.View({{c.x.x + 0.5, c.x.y}});
  ExpectSameAs(v, m, &ProposePso);
  // Never sensed itself: PSO.
  SearchView w = v;
  w.own_best = {};
  ExpectSameAs(w, m, &ProposePso);
  // No neighbours: still PSO.
  SearchView lone = v;
  lone.neighbours = {};
  ExpectSameAs(lone, m, &ProposePso);
}

TEST(HcPsoTest, PsoStandStillPassesThrough) {
  PsoCase c;
  c.params.c1 = 0;
  c.params.c2 = 0;
  const std::vector<Point> close = {{c.x.x + 0.1, c.x.y}};
  const SearchView v = c.View(close);
  SearchMemory m;  // zero velocity, no attraction: the repulsion wins
  const SearchAlgorithm* hc = FindSearchAlgorithm("hcpso");
  Rng rng(1);
  const Proposal p = hc->Propose(v, m, rng);
  EXPECT_TRUE(p.stay);
  EXPECT_EQ(p.goal, c.x);
  ExpectSameAs(v, m, &ProposePso);
}

TEST(HcPsoTest, PsoAndEcoliRegisteredAsTheBuildingBlocks) {
  // The registered "pso" and "ecoli" are ProposePso and ProposeEcoli.
  PsoCase c;
  const SearchView v = c.View({{c.x.x + 0.5, c.x.y}});
  for (const auto& [name, fn] :
       {std::pair{"pso", &ProposePso}, std::pair{"ecoli", &ProposeEcoli}}) {
    const SearchAlgorithm* alg = FindSearchAlgorithm(name);
    ASSERT_NE(alg, nullptr);
    Rng a(3), b(3);
    SearchMemory ma, mb;
    ma.velocity = mb.velocity = {0.2, 0.2};
    const Proposal pa = alg->Propose(v, ma, a);
    const Proposal pb = fn(v, mb, b);
    EXPECT_EQ(pa.goal, pb.goal) << name;
    EXPECT_EQ(ma.heading, mb.heading) << name;
    EXPECT_EQ(ma.velocity, mb.velocity) << name;
  }
}

}  // namespace
}  // namespace vigil
