#include "core/signal_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <latch>
#include <memory>
#include <numbers>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include "core/grid_line.h"

namespace vigil {
namespace {

// True when `s` contains `part`; the failure shows the whole message.
::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

// Paper eq. 1 with no walls, written out independently of the code under
// test: 20 log10(d) + 20 log10(f) + 20 log10(4 pi / c).
double Fspl(double d_m, double f_hz) {
  return 20 * std::log10(d_m) + 20 * std::log10(f_hz) +
         20 * std::log10(4 * std::numbers::pi / 299792458.0);
}

bool Same(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

SignalMap Compute(const OccupancyGrid& g, Cell source, const SignalParams& p = {}) {
  Result<SignalMap> r = SignalMap::Compute(g, g.cell_center(source), p);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return std::move(r).value();
}

// ---------------------------------------------------------------- grid line

std::vector<Cell> Line(Cell a, Cell b) {
  std::vector<Cell> out;
  ForEachLineCell(a, b, [&](int x, int y) { out.push_back({x, y}); });
  return out;
}

// A visitor returning false ends the walk at that cell: the cells before
// it and it, no more, on both kinds of line (major axis x and y).
TEST(GridLineTest, ABoolVisitorEndsTheWalk) {
  for (const Cell b : {Cell{7, 3}, Cell{-2, 9}}) {
    const std::vector<Cell> whole = Line({0, 0}, b);
    for (std::size_t stop = 0; stop < whole.size(); ++stop) {
      std::vector<Cell> seen;
      ForEachLineCell(Cell{0, 0}, b, [&](int x, int y) {
        seen.push_back({x, y});
        return seen.size() <= stop;
      });
      EXPECT_EQ(seen, std::vector<Cell>(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(stop + 1)));
    }
  }
}

TEST(GridLineTest, HandWorkedLines) {
  // (0,0) -> (4,2): minor offset at step i is i*2/4 rounded half up:
  // 0, 0.5, 1, 1.5, 2 -> 0, 1, 1, 2, 2.
  EXPECT_EQ(Line({0, 0}, {4, 2}),
            (std::vector<Cell>{{0, 0}, {1, 1}, {2, 1}, {3, 2}, {4, 2}}));
  // Its mirror image in x.
  EXPECT_EQ(Line({0, 0}, {-4, 2}),
            (std::vector<Cell>{{0, 0}, {-1, 1}, {-2, 1}, {-3, 2}, {-4, 2}}));
  // (0,0) -> (5,2): 0, .4, .8, 1.2, 1.6, 2 -> 0, 0, 1, 1, 2, 2.
  EXPECT_EQ(Line({0, 0}, {5, 2}),
            (std::vector<Cell>{{0, 0}, {1, 0}, {2, 1}, {3, 1}, {4, 2}, {5, 2}}));
  // y-major, offset start: (3,1) -> (2,-3): x offsets 0, .25, .5, .75, 1 ->
  // 0, 0, 1, 1, 1 towards -x.
  EXPECT_EQ(Line({3, 1}, {2, -3}),
            (std::vector<Cell>{{3, 1}, {3, 0}, {2, -1}, {2, -2}, {2, -3}}));
  EXPECT_EQ(Line({7, 7}, {7, 7}), (std::vector<Cell>{{7, 7}}));
  EXPECT_EQ(Line({0, 0}, {3, 3}), (std::vector<Cell>{{0, 0}, {1, 1}, {2, 2}, {3, 3}}));
  EXPECT_EQ(Line({0, 0}, {0, -2}), (std::vector<Cell>{{0, 0}, {0, -1}, {0, -2}}));
}

TEST(GridLineTest, PropertiesOnRandomLines) {
  std::mt19937_64 rng(424242);
  auto coord = [&](int span) { return static_cast<int>(rng() % (2 * span + 1)) - span; };
  for (int trial = 0; trial < 3000; ++trial) {
    const Cell a{coord(20), coord(20)};
    const int dx = coord(40), dy = coord(40);
    const Cell b{a.x + dx, a.y + dy};
    const std::vector<Cell> l = Line(a, b);
    const int ax = std::abs(dx), ay = std::abs(dy);
    const int major = std::max(ax, ay), minor = std::min(ax, ay);
    SCOPED_TRACE(::testing::Message() << "(" << a.x << "," << a.y << ") + (" << dx << "," << dy
                                      << ")");
    ASSERT_EQ(l.size(), static_cast<std::size_t>(major + 1));
    EXPECT_EQ(l.front(), a);
    EXPECT_EQ(l.back(), b);
    for (std::size_t i = 1; i < l.size(); ++i) {
      const int sx = l[i].x - l[i - 1].x, sy = l[i].y - l[i - 1].y;
      ASSERT_EQ(std::max(std::abs(sx), std::abs(sy)), 1) << "step " << i;
    }
    // Minor offset at step i = round_half_up(i * minor / major), signed.
    for (int i = 0; i <= major; ++i) {
      const int off = major == 0 ? 0 : (2 * i * minor + major) / (2 * major);
      const Cell c = l[i];
      if (ax >= ay) {
        EXPECT_EQ(c.x - a.x, dx < 0 ? -i : i);
        EXPECT_EQ(c.y - a.y, dy < 0 ? -off : off);
      } else {
        EXPECT_EQ(c.y - a.y, dy < 0 ? -i : i);
        EXPECT_EQ(c.x - a.x, dx < 0 ? -off : off);
      }
    }
    // Mirror images: in x, in y, and (transposed) in the diagonal.
    const std::vector<Cell> mx = Line(a, {a.x - dx, a.y + dy});
    const std::vector<Cell> my = Line(a, {a.x + dx, a.y - dy});
    const std::vector<Cell> tr = Line(a, {a.x + dy, a.y + dx});
    ASSERT_EQ(mx.size(), l.size());
    ASSERT_EQ(my.size(), l.size());
    ASSERT_EQ(tr.size(), l.size());
    for (std::size_t i = 0; i < l.size(); ++i) {
      EXPECT_EQ(mx[i], (Cell{2 * a.x - l[i].x, l[i].y}));
      EXPECT_EQ(my[i], (Cell{l[i].x, 2 * a.y - l[i].y}));
      EXPECT_EQ(tr[i], (Cell{a.x + (l[i].y - a.y), a.y + (l[i].x - a.x)}));
    }
  }
}

// -------------------------------------------------------------- signal map

TEST(SignalMapTest, FreeSpaceLoss) {
  EXPECT_NEAR(FreeSpaceLossDb(1.0, 2.4e9), 40.05, 0.01);
  EXPECT_NEAR(FreeSpaceLossDb(10.0, 2.4e9), 60.05, 0.01);
  EXPECT_NEAR(FreeSpaceLossDb(1.0, 2.4e9), Fspl(1.0, 2.4e9), 1e-9);
  EXPECT_NEAR(FreeSpaceLossDb(3.7, 5.8e9), Fspl(3.7, 5.8e9), 1e-9);
  // Doubling the distance costs 20 log10 2 = 6.0206 dB.
  EXPECT_NEAR(FreeSpaceLossDb(2.0, 2.4e9) - FreeSpaceLossDb(1.0, 2.4e9), 6.0206, 1e-4);
}

TEST(SignalMapTest, PaperNumbersOnAnEmptyGrid) {
  const OccupancyGrid g(120, 3, 0.1);
  const SignalMap m = Compute(g, {5, 1});
  EXPECT_EQ(m.source_cell(), (Cell{5, 1}));
  EXPECT_EQ(m.width(), 120);
  EXPECT_EQ(m.height(), 3);
  EXPECT_NEAR(m.rssi({15, 1}), -20.05, 0.01);   // 10 cells = 1 m
  EXPECT_NEAR(m.rssi({105, 1}), -40.05, 0.01);  // 100 cells = 10 m
  EXPECT_EQ(m.walls({105, 1}), 0);
  // The "found" threshold of -20 dBm lies just inside 1 m.
  EXPECT_GT(m.rssi({14, 1}), -20.0f);
  EXPECT_LT(m.rssi({15, 1}), -20.0f);
}

TEST(SignalMapTest, EveryCellOfAnEmptyGridFollowsEquationOne) {
  const double res = 0.05;
  const OccupancyGrid g(60, 45, res, {-3.0, 1.5});
  const Cell s{17, 29};
  const SignalMap m = Compute(g, s);
  // A 3-4-5 triangle: 12 and 16 cells -> 20 cells = 1 m at 0.05 m a cell.
  EXPECT_NEAR(m.rssi({s.x - 12, s.y - 16}), -20.05, 0.01);
  EXPECT_NEAR(m.rssi({s.x - 12, s.y - 16}), 20 - Fspl(1.0, 2.4e9), 1e-4);
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      const double d = std::max(std::hypot(x - s.x, y - s.y) * res, 0.5 * res);
      ASSERT_NEAR(m.rssi({x, y}), 20 - Fspl(d, 2.4e9), 1e-4) << x << "," << y;
      ASSERT_EQ(m.walls({x, y}), 0);
    }
  }
}

TEST(SignalMapTest, SourceCellUsesTheHalfCellClamp) {
  const double res = 0.1;
  const OccupancyGrid g(9, 9, res);
  const SignalMap m = Compute(g, {4, 4});
  EXPECT_NEAR(m.rssi({4, 4}), 20 - FreeSpaceLossDb(0.5 * res, 2.4e9), 1e-4);
  EXPECT_TRUE(std::isfinite(m.rssi({4, 4})));
  // The source cell is the strongest, and strictly stronger than its
  // neighbours at one cell.
  EXPECT_EQ(m.max_dbm(), m.rssi({4, 4}));
  EXPECT_GT(m.rssi({4, 4}), m.rssi({5, 4}));
  EXPECT_NEAR(m.rssi({4, 4}) - m.rssi({5, 4}), 20 * std::log10(2.0), 1e-4);

  SignalParams p;
  p.min_distance_cells = 1.0;
  const SignalMap m1 = Compute(g, {4, 4}, p);
  EXPECT_NEAR(m1.rssi({4, 4}), 20 - FreeSpaceLossDb(res, 2.4e9), 1e-4);
  EXPECT_NEAR(m1.rssi({4, 4}), m1.rssi({5, 4}), 1e-5);
}

TEST(SignalMapTest, SourceAnywhereInACellMeansItsCentre) {
  const OccupancyGrid g(20, 10, 0.2, {1.0, -1.0});
  const SignalMap centre = Compute(g, {6, 3});
  // Cell (6,3) spans x in [2.2, 2.4), y in [-0.4, -0.2).
  Result<SignalMap> corner = SignalMap::Compute(g, {2.21, -0.39});
  ASSERT_TRUE(corner.ok()) << corner.status().message();
  EXPECT_EQ(corner->source_cell(), (Cell{6, 3}));
  ASSERT_EQ(corner->values().size(), centre.values().size());
  for (std::size_t i = 0; i < centre.values().size(); ++i) {
    EXPECT_TRUE(Same(corner->values()[i], centre.values()[i])) << i;
  }
}

// A 40 x 9 corridor, source at (3, 4), and full-height wall columns at
// x = 10, 16, 22 (the first `walls` of them).
const int kWallColumns[3] = {10, 16, 22};
OccupancyGrid Corridor(int walls) {
  OccupancyGrid g(40, 9, 0.1);
  for (int k = 0; k < walls; ++k) {
    for (int y = 0; y < 9; ++y) g.set_occupied({kWallColumns[k], y}, true);
  }
  return g;
}

TEST(SignalMapTest, EachWallCellCrossedCostsFourDb) {
  const Cell s{3, 4};
  const SignalMap open = Compute(Corridor(0), s);
  for (int walls = 1; walls <= 3; ++walls) {
    SCOPED_TRACE(walls);
    const OccupancyGrid g = Corridor(walls);
    const SignalMap m = Compute(g, s);
    // On the source's row, beyond all walls: exactly `walls` cells crossed.
    EXPECT_EQ(m.walls({30, 4}), walls);
    EXPECT_NEAR(m.rssi({30, 4}), open.rssi({30, 4}) - 4.0 * walls, 1e-4);
    EXPECT_NEAR(m.rssi({30, 4}), 20 - Fspl(2.7, 2.4e9) - 4.0 * walls, 1e-4);
    // Everywhere the line is x-major it crosses each wall column in exactly
    // one cell, so walls(c) = wall columns strictly between source and c.
    // Walls attenuate, they do not block: cells behind them have a value.
    int checked = 0;
    for (int y = 0; y < 9; ++y) {
      for (int x = 0; x < 40; ++x) {
        const Cell c{x, y};
        if (g.occupied(c)) {
          EXPECT_TRUE(std::isnan(m.rssi(c)));
          EXPECT_EQ(m.walls(c), 0);
          continue;
        }
        ASSERT_TRUE(std::isfinite(m.rssi(c)));
        if (std::abs(x - s.x) < std::abs(y - s.y)) continue;
        int expect = 0;
        for (int k = 0; k < walls; ++k) expect += kWallColumns[k] < x;
        EXPECT_EQ(m.walls(c), expect) << x << "," << y;
        EXPECT_NEAR(m.rssi(c), open.rssi(c) - 4.0 * expect, 1e-4) << x << "," << y;
        ++checked;
      }
    }
    EXPECT_GT(checked, 200);
  }
}

TEST(SignalMapTest, WallLossParameterIsRespected) {
  SignalParams p;
  p.wall_loss_db = 7.5;
  const SignalMap open = Compute(Corridor(0), {3, 4}, p);
  const SignalMap m = Compute(Corridor(3), {3, 4}, p);
  EXPECT_EQ(m.walls({35, 5}), 3);
  EXPECT_NEAR(m.rssi({35, 5}), open.rssi({35, 5}) - 22.5, 1e-4);
  EXPECT_NEAR(m.rssi({12, 4}), open.rssi({12, 4}) - 7.5, 1e-4);
  p.wall_loss_db = 0.0;
  const SignalMap none = Compute(Corridor(3), {3, 4}, p);
  EXPECT_NEAR(none.rssi({35, 5}), open.rssi({35, 5}), 1e-5);
}

TEST(SignalMapTest, TransmitPowerAndFrequencyShiftEveryValue) {
  const OccupancyGrid g = Corridor(2);
  const SignalMap base = Compute(g, {3, 4});
  SignalParams p;
  p.tx_power_dbm = 10.0;
  p.frequency_hz = 5.8e9;
  const SignalMap m = Compute(g, {3, 4}, p);
  const double shift = -10.0 - 20 * std::log10(5.8e9 / 2.4e9);
  for (std::size_t i = 0; i < base.values().size(); ++i) {
    if (std::isnan(base.values()[i])) {
      EXPECT_TRUE(std::isnan(m.values()[i]));
    } else {
      EXPECT_NEAR(m.values()[i], base.values()[i] + shift, 1e-4) << i;
    }
  }
  EXPECT_EQ(m.params(), p);
}

TEST(SignalMapTest, WallCountsFollowTheLineFromTheSource) {
  std::mt19937_64 rng(31337);
  OccupancyGrid g(35, 28, 0.1);
  for (int i = 0; i < g.cell_count(); ++i) g.set_occupied(g.cell_at_index(i), rng() % 100 < 20);
  const Cell s{11, 17};
  g.set_occupied(s, false);
  const SignalMap m = Compute(g, s);
  const SignalMap open = Compute(OccupancyGrid(35, 28, 0.1), s);
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      if (g.occupied({x, y})) continue;
      int walls = 0;
      ForEachLineCell(s, Cell{x, y}, [&](int cx, int cy) { walls += g.occupied({cx, cy}); });
      ASSERT_EQ(m.walls({x, y}), walls) << x << "," << y;
      ASSERT_NEAR(m.rssi({x, y}), open.rssi({x, y}) - 4.0 * walls, 1e-4);
    }
  }
}

TEST(SignalMapTest, SymmetricLayoutsGiveSymmetricMaps) {
  // 41 x 41, source in the middle, obstacles invariant under the eight
  // symmetries of the square (mirror in x, in y, and the diagonal).
  const int n = 41, c = 20;
  std::mt19937_64 rng(8);
  OccupancyGrid g(n, n, 0.1);
  for (int a = 0; a <= c; ++a) {
    for (int b = a; b <= c; ++b) {
      if (a == 0 && b == 0) continue;
      if (rng() % 100 >= 8) continue;
      for (int sx : {-1, 1}) {
        for (int sy : {-1, 1}) {
          g.set_occupied({c + sx * a, c + sy * b}, true);
          g.set_occupied({c + sx * b, c + sy * a}, true);
        }
      }
    }
  }
  const SignalMap m = Compute(g, {c, c});
  int walled = 0;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const float v = m.rssi({x, y});
      ASSERT_TRUE(Same(v, m.rssi({2 * c - x, y}))) << x << "," << y;
      ASSERT_TRUE(Same(v, m.rssi({x, 2 * c - y}))) << x << "," << y;
      ASSERT_TRUE(Same(v, m.rssi({y, x}))) << x << "," << y;
      ASSERT_EQ(m.walls({x, y}), m.walls({2 * c - x, y}));
      ASSERT_EQ(m.walls({x, y}), m.walls({y, x}));
      walled += m.walls({x, y}) > 0;
    }
  }
  EXPECT_GT(walled, 100);  // the obstacles do shadow part of the room

  // A rectangle symmetric about the source's column only.
  OccupancyGrid r(31, 20, 0.1);
  for (int k = 0; k < 25; ++k) {
    const int dx = static_cast<int>(rng() % 16), y = static_cast<int>(rng() % 20);
    if (dx == 0 && y == 7) continue;
    r.set_occupied({15 + dx, y}, true);
    r.set_occupied({15 - dx, y}, true);
  }
  const SignalMap mr = Compute(r, {15, 7});
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 31; ++x) {
      ASSERT_TRUE(Same(mr.rssi({x, y}), mr.rssi({30 - x, y}))) << x << "," << y;
    }
  }
}

TEST(SignalMapTest, OccupiedAndOutsideCellsHaveNoSignal) {
  OccupancyGrid g(10, 6, 0.1);
  g.set_occupied({7, 2}, true);
  g.set_occupied({0, 5}, true);
  const SignalMap m = Compute(g, {2, 2});
  EXPECT_TRUE(std::isnan(m.rssi({7, 2})));
  EXPECT_TRUE(std::isnan(m.rssi({0, 5})));
  EXPECT_TRUE(std::isnan(m.rssi({-1, 2})));
  EXPECT_TRUE(std::isnan(m.rssi({10, 2})));
  EXPECT_TRUE(std::isnan(m.rssi({2, 6})));
  EXPECT_TRUE(std::isnan(m.rssi({2, -1})));
  EXPECT_EQ(m.walls({8, 2}), 1);  // behind the single wall cell
  ASSERT_EQ(m.values().size(), 60u);
  float lo = INFINITY;
  int nan = 0;
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 10; ++x) {
      const float v = m.values()[static_cast<std::size_t>(y) * 10 + x];
      EXPECT_TRUE(Same(v, m.rssi({x, y})));
      if (std::isnan(v)) {
        ++nan;
      } else {
        lo = std::min(lo, v);
      }
    }
  }
  EXPECT_EQ(nan, 2);
  EXPECT_EQ(m.min_dbm(), lo);
  EXPECT_EQ(m.max_dbm(), m.rssi({2, 2}));
}

TEST(SignalMapTest, RejectsSourcesOutsideOrOnWalls) {
  OccupancyGrid g(10, 6, 0.5, {-2.0, 1.0});  // spans x [-2, 3), y [1, 4)
  g.set_occupied({4, 4}, true);              // x [0, 0.5), y [3, 3.5)
  for (Point p : {Point{-2.1, 2.0}, Point{3.0, 2.0}, Point{0.0, 0.99}, Point{0.0, 4.0},
                  Point{100.0, -100.0}}) {
    Result<SignalMap> r = SignalMap::Compute(g, p);
    ASSERT_FALSE(r.ok()) << p.x << "," << p.y;
    EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
    EXPECT_TRUE(Contains(r.status().message(), "outside"));
  }
  Result<SignalMap> wall = SignalMap::Compute(g, {0.25, 3.25});
  ASSERT_FALSE(wall.ok());
  EXPECT_TRUE(Contains(wall.status().message(), "occupied"));
  // The corners of the map are inside.
  EXPECT_TRUE(SignalMap::Compute(g, {-2.0, 1.0}).ok());
  EXPECT_TRUE(SignalMap::Compute(g, {2.99, 3.99}).ok());
}

// ------------------------------------------------------------------- cache

TEST(SignalMapCacheTest, ComputesEachKeyOnce) {
  const OccupancyGrid g = Corridor(1);
  SignalMapCache cache;
  EXPECT_EQ(cache.computed(), 0);
  auto a = cache.Get("corridor", g, g.cell_center({3, 4}));
  ASSERT_TRUE(a.ok()) << a.status().message();
  auto b = cache.Get("corridor", g, g.cell_center({3, 4}));
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(cache.computed(), 1);
  EXPECT_EQ(a.value().get(), b.value().get());
  // Another point in the same cell is the same source.
  auto c = cache.Get("corridor", g, {0.301, 0.499});
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.value().get(), a.value().get());
  EXPECT_EQ(cache.computed(), 1);
  // The cached map is the map.
  const SignalMap direct = Compute(g, {3, 4});
  for (std::size_t i = 0; i < direct.values().size(); ++i) {
    ASSERT_TRUE(Same(direct.values()[i], a.value()->values()[i]));
  }

  auto d = cache.Get("corridor", g, g.cell_center({30, 4}));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(cache.computed(), 2);
  EXPECT_NE(d.value().get(), a.value().get());
  EXPECT_EQ(d.value()->source_cell(), (Cell{30, 4}));

  SignalParams p;
  p.wall_loss_db = 6.0;
  auto e = cache.Get("corridor", g, g.cell_center({3, 4}), p);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(cache.computed(), 3);
  EXPECT_NE(e.value().get(), a.value().get());
  EXPECT_EQ(e.value()->params().wall_loss_db, 6.0);

  auto f = cache.Get("other map", g, g.cell_center({3, 4}));
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(cache.computed(), 4);
  EXPECT_NE(f.value().get(), a.value().get());

  // The first map is still served from the cache.
  auto again = cache.Get("corridor", g, g.cell_center({3, 4}));
  EXPECT_EQ(again.value().get(), a.value().get());
  EXPECT_EQ(cache.computed(), 4);
}

TEST(SignalMapCacheTest, BadSourcesAreErrorsEveryTime) {
  const OccupancyGrid g = Corridor(1);
  SignalMapCache cache;
  for (int i = 0; i < 2; ++i) {
    auto r = cache.Get("corridor", g, g.cell_center({10, 4}));  // a wall cell
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(Contains(r.status().message(), "occupied"));
    auto o = cache.Get("corridor", g, {-1.0, 0.2});
    ASSERT_FALSE(o.ok());
    EXPECT_TRUE(Contains(o.status().message(), "outside"));
  }
}

TEST(SignalMapCacheTest, ConcurrentFirstRequestsComputeOnce) {
  OccupancyGrid g(120, 120, 0.05);
  for (int x = 10; x < 110; ++x) g.set_occupied({x, 60}, true);
  for (int round = 0; round < 10; ++round) {
    SignalMapCache cache;
    std::latch go(4);
    const SignalMap* got[4] = {};
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
      threads.emplace_back([&, t] {
        go.arrive_and_wait();
        auto r = cache.Get("big", g, g.cell_center({20, 20}));
        got[t] = r.ok() ? r.value().get() : nullptr;
      });
    }
    for (std::thread& t : threads) t.join();
    EXPECT_EQ(cache.computed(), 1) << "round " << round;
    ASSERT_NE(got[0], nullptr);
    for (int t = 1; t < 4; ++t) EXPECT_EQ(got[t], got[0]);
    // The shared pointers are kept alive by the cache.
    EXPECT_EQ(got[0]->source_cell(), (Cell{20, 20}));
  }
}

}  // namespace
}  // namespace vigil
