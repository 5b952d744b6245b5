#include "core/map_bundle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/patrol_graph.h"

namespace vigil {
namespace {

// True when `s` contains `part`; the failure shows the whole message.
::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

// 12 x 8 cells of 0.5 m, lower-left corner at (-1, 2): the map spans
// x [-1, 5), y [2, 6). Cell (cx, cy) covers x [-1 + cx/2, -1 + (cx+1)/2).
//   - column x = 8 is a full wall; x = 9..11 is a pocket no robot can reach;
//   - cell (3, 4) is a lone pillar.
OccupancyGrid Grid() {
  OccupancyGrid g(12, 8, 0.5, {-1.0, 2.0});
  for (int y = 0; y < 8; ++y) g.set_occupied({8, y}, true);
  g.set_occupied({3, 4}, true);
  return g;
}

// World centre of cell (cx, cy).
Point Centre(int cx, int cy) { return {-1.0 + (cx + 0.5) * 0.5, 2.0 + (cy + 0.5) * 0.5}; }

// Node 0 (1,1) -- node 1 (5,1) -- node 2; node 2's pixel is a parameter.
// Node lines: 0 on line 2, 1 on line 4, 2 on line 7.
std::string GraphText(int n2x = 5, int n2y = 6, const std::string& header = "3 12 8 0.5 0 0") {
  return header + "\n" +
         "0 1 1 1\n"
         "1 E 4\n"
         "1 5 1 2\n"
         "0 W 4\n"
         "2 N 5\n" +
         "2 " + std::to_string(n2x) + " " + std::to_string(n2y) + " 1\n" +
         "1 S 5\n";
}

const MapFiles kFiles{"maps/t.json", "maps/t.yaml", "maps/t.pgm", "maps/t.graph"};

PatrolGraph Graph(const std::string& text) {
  Result<PatrolGraph> g = ParsePatrolGraph(text, kFiles.graph, Point{-1.0, 2.0});
  EXPECT_TRUE(g.ok()) << g.status().message();
  return g.ok() ? g.value() : PatrolGraph{};
}

SourceSpec Spec(const std::string& name, Point p, int index) {
  return {name, p, "note " + name, "maps/t.json: /sources/" + std::to_string(index)};
}

Result<std::shared_ptr<const MapBundle>> Assemble(const std::string& graph,
                                                  std::vector<SourceSpec> sources = {},
                                                  OccupancyGrid grid = Grid()) {
  return AssembleMapBundle("t", "a test map", kFiles, std::move(grid), Graph(graph),
                           std::move(sources));
}

void ExpectInvalid(const Result<std::shared_ptr<const MapBundle>>& r,
                   std::initializer_list<std::string> parts) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
  for (const std::string& p : parts) EXPECT_TRUE(Contains(r.status().message(), p)) << p;
}

TEST(MapBundleTest, AssemblesAValidBundle) {
  // "open" lies off-centre in cell (2, 5): x (0.4 + 1) / 0.5 = 2.8, y (4.6 - 2) / 0.5 = 5.2.
  auto r = Assemble(GraphText(), {Spec("open", {0.4, 4.6}, 0), Spec("corner", {-0.9, 2.1}, 1)});
  ASSERT_TRUE(r.ok()) << r.status().message();
  const MapBundle& b = *r.value();
  EXPECT_EQ(b.name(), "t");
  EXPECT_EQ(b.description(), "a test map");
  EXPECT_EQ(b.files().graph, "maps/t.graph");
  EXPECT_EQ(b.files().image, "maps/t.pgm");
  EXPECT_EQ(b.grid().width(), 12);
  EXPECT_EQ(b.grid().height(), 8);
  EXPECT_TRUE(b.grid().occupied({3, 4}));
  EXPECT_EQ(b.graph().size(), 3);
  EXPECT_EQ(b.graph().nodes[2].cell, (Cell{5, 6}));
  // The free-space labels describe the bundle's own grid.
  EXPECT_TRUE(b.free_space().connected({1, 1}, {5, 6}));
  EXPECT_FALSE(b.free_space().connected({1, 1}, {10, 6}));
  EXPECT_EQ(b.free_space().component({8, 0}), -1);

  ASSERT_EQ(b.sources().size(), 2u);
  EXPECT_EQ(b.sources()[0].name, "open");
  EXPECT_EQ(b.sources()[0].position, (Point{0.4, 4.6}));  // as given
  EXPECT_EQ(b.sources()[0].cell, (Cell{2, 5}));
  EXPECT_EQ(b.sources()[0].note, "note open");
  EXPECT_EQ(b.sources()[1].name, "corner");
  EXPECT_EQ(b.sources()[1].cell, (Cell{0, 0}));

  const SignalSource* s = b.FindSource("corner");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s, &b.sources()[1]);
  EXPECT_EQ(b.FindSource("open"), &b.sources()[0]);
  EXPECT_EQ(b.FindSource("nope"), nullptr);
  EXPECT_EQ(b.FindSource(""), nullptr);
}

TEST(MapBundleTest, NoSourcesIsFine) {
  auto r = Assemble(GraphText());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r.value()->sources().empty());
}

TEST(MapBundleTest, RejectsNodeOnOccupiedCell) {
  ExpectInvalid(Assemble(GraphText(3, 4)), {"maps/t.graph:7:", "node 2", "occupied"});
  ExpectInvalid(Assemble(GraphText(8, 3)), {"maps/t.graph:7:", "occupied"});
}

TEST(MapBundleTest, RejectsNodeUnreachableThroughFreeSpace) {
  // (10, 6) is free but behind the wall at x = 8.
  ExpectInvalid(Assemble(GraphText(10, 6)), {"maps/t.graph:7:", "node 2", "reached"});
}

TEST(MapBundleTest, RejectsDisconnectedGraph) {
  // Node 2 (line 6) has no edges; 0 - 1 is connected on its own.
  const std::string text =
      "3 12 8 0.5 0 0\n"
      "0 1 1 1\n"
      "1 E 4\n"
      "1 5 1 1\n"
      "0 W 4\n"
      "2 5 6 0\n";
  ExpectInvalid(Assemble(text), {"maps/t.graph:6:", "disconnected", "node 2"});
}

TEST(MapBundleTest, RejectsGraphForAnotherImage) {
  ExpectInvalid(Assemble(GraphText(5, 6, "3 11 8 0.5 0 0")), {"maps/t.graph", "11 x 8", "12 x 8"});
  ExpectInvalid(Assemble(GraphText(5, 6, "3 12 9 0.5 0 0")), {"maps/t.graph", "12 x 9", "12 x 8"});
  ExpectInvalid(Assemble(GraphText(5, 6, "3 12 8 0.25 0 0")), {"maps/t.graph", "resolution"});
}

TEST(MapBundleTest, RejectsSourceOutsideTheMap) {
  for (Point p : {Point{-1.5, 3.0}, Point{5.0, 3.0}, Point{0.0, 1.9}, Point{0.0, 6.0}}) {
    SCOPED_TRACE(::testing::Message() << p.x << "," << p.y);
    ExpectInvalid(Assemble(GraphText(), {Spec("a", Centre(1, 1), 0), Spec("far", p, 1)}),
                  {"maps/t.json: /sources/1", "far", "outside"});
  }
}

TEST(MapBundleTest, RejectsSourceOnAWall) {
  ExpectInvalid(Assemble(GraphText(), {Spec("w", Centre(8, 3), 0)}),
                {"maps/t.json: /sources/0", "occupied"});
  ExpectInvalid(Assemble(GraphText(), {Spec("p", Centre(3, 4), 0)}), {"occupied"});
}

TEST(MapBundleTest, RejectsSourceInAnUnreachablePocket) {
  ExpectInvalid(Assemble(GraphText(), {Spec("pocket", Centre(10, 5), 0)}),
                {"maps/t.json: /sources/0", "pocket", "reached"});
}

TEST(MapBundleTest, RejectsDuplicateSourceNames) {
  ExpectInvalid(Assemble(GraphText(), {Spec("s", Centre(1, 1), 0), Spec("t", Centre(2, 2), 1),
                                       Spec("s", Centre(6, 6), 2)}),
                {"maps/t.json: /sources/2", "'s'", "twice"});
}

TEST(MapBundleTest, MakeSourceChecksLikeAssembly) {
  auto r = Assemble(GraphText());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const MapBundle& b = *r.value();

  // x (2.9 + 1) / 0.5 = 7.8, y (2.0 - 2) / 0.5 = 0: cell (7, 0), just left
  // of the wall and on the map's bottom edge.
  Result<SignalSource> ok = b.MakeSource("cli", {2.9, 2.0}, "--source");
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_EQ(ok->name, "cli");
  EXPECT_EQ(ok->cell, (Cell{7, 0}));
  EXPECT_EQ(ok->position, (Point{2.9, 2.0}));

  auto bad = [&](Point p, const char* what) {
    Result<SignalSource> s = b.MakeSource("cli", p, "--source");
    ASSERT_FALSE(s.ok()) << p.x << "," << p.y;
    EXPECT_EQ(s.status().code(), Status::Code::kInvalidArgument);
    EXPECT_TRUE(Contains(s.status().message(), "--source"));
    EXPECT_TRUE(Contains(s.status().message(), what));
  };
  bad({-1.01, 3.0}, "outside");
  bad({1e12, 3.0}, "outside");
  bad({std::numeric_limits<double>::quiet_NaN(), 3.0}, "outside");
  bad({0.0, std::numeric_limits<double>::infinity()}, "outside");
  bad(Centre(8, 7), "occupied");
  bad(Centre(11, 0), "reached");
}

}  // namespace
}  // namespace vigil
