#include "core/patrol_graph.h"

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>
#include <vector>

namespace vigil {
namespace {

// True when `s` contains `part`; the failure shows the whole message.
::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

// A three-node graph in patrolling_sim's layout, one token per line, so the
// line of every token is known: kBase[i] is line i + 1.
//
//     2 (5,5)
//     |  3 px
//     1 (5,2) --- 4 px --- 0 (1,2)
const std::vector<std::string> kBase = {
    "3",     // L1  vertex count
    "10",    // L2  image width
    "8",     // L3  image height
    "0.5",   // L4  resolution
    "0.25",  // L5  offset x
    "-0.5",  // L6  offset y
    "",      // L7
    "0",     // L8  id
    "1",     // L9  x
    "2",     // L10 y
    "1",     // L11 neighbour count
    "1",     // L12   neighbour id
    "E",     // L13   direction
    "4",     // L14   cost
    "",      // L15
    "1",     // L16 id
    "5",     // L17 x
    "2",     // L18 y
    "2",     // L19 neighbour count
    "0",     // L20   neighbour id
    "W",     // L21
    "4",     // L22
    "2",     // L23   neighbour id
    "N",     // L24
    "3",     // L25
    "",      // L26
    "2",     // L27 id
    "5",     // L28 x
    "5",     // L29 y
    "1",     // L30 neighbour count
    "1",     // L31   neighbour id
    "S",     // L32
    "3",     // L33
};

std::string Join(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) {
    s += l;
    s += '\n';
  }
  return s;
}

// kBase with line `line` (1-based) replaced.
std::string WithLine(int line, const std::string& text) {
  std::vector<std::string> l = kBase;
  l.at(line - 1) = text;
  return Join(l);
}

void ExpectInvalid(const Result<PatrolGraph>& r, std::initializer_list<std::string> parts) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
  for (const std::string& p : parts) EXPECT_TRUE(Contains(r.status().message(), p)) << p;
}

TEST(PatrolGraphTest, ParsesPatrollingSimLayout) {
  const Point origin{1.0, -2.0};
  Result<PatrolGraph> r = ParsePatrolGraph(Join(kBase), "t.graph", origin);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PatrolGraph& g = r.value();
  EXPECT_EQ(g.size(), 3);
  EXPECT_EQ(g.image_width, 10);
  EXPECT_EQ(g.image_height, 8);
  EXPECT_DOUBLE_EQ(g.resolution, 0.5);
  EXPECT_EQ(g.offset, (Point{0.25, -0.5}));
  EXPECT_TRUE(g.warnings.empty());

  // position = origin + offset + (px + 0.5) * res
  //   node 0 (1,2): x = 1 + 0.25 + 1.5*0.5 = 2.0,  y = -2 - 0.5 + 2.5*0.5 = -1.25
  //   node 1 (5,2): x = 1 + 0.25 + 5.5*0.5 = 4.0,  y = -1.25
  //   node 2 (5,5): x = 4.0,                       y = -2 - 0.5 + 5.5*0.5 = 0.25
  const Cell cells[3] = {{1, 2}, {5, 2}, {5, 5}};
  const Point pos[3] = {{2.0, -1.25}, {4.0, -1.25}, {4.0, 0.25}};
  const int lines[3] = {8, 16, 27};
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(g.nodes[i].id, i);
    EXPECT_EQ(g.nodes[i].cell, cells[i]);
    EXPECT_DOUBLE_EQ(g.nodes[i].position.x, pos[i].x);
    EXPECT_DOUBLE_EQ(g.nodes[i].position.y, pos[i].y);
    EXPECT_EQ(g.nodes[i].line, lines[i]);
  }

  ASSERT_EQ(g.nodes[0].edges.size(), 1u);
  EXPECT_EQ(g.nodes[0].edges[0].to, 1);
  EXPECT_EQ(g.nodes[0].edges[0].cost_px, 4);
  EXPECT_DOUBLE_EQ(g.nodes[0].edges[0].cost_m, 2.0);
  EXPECT_EQ(g.nodes[0].edges[0].direction, "E");
  ASSERT_EQ(g.nodes[1].edges.size(), 2u);
  EXPECT_EQ(g.nodes[1].edges[0].to, 0);
  EXPECT_EQ(g.nodes[1].edges[0].direction, "W");
  EXPECT_EQ(g.nodes[1].edges[1].to, 2);
  EXPECT_EQ(g.nodes[1].edges[1].cost_px, 3);
  EXPECT_DOUBLE_EQ(g.nodes[1].edges[1].cost_m, 1.5);
  ASSERT_EQ(g.nodes[2].edges.size(), 1u);
  EXPECT_EQ(g.nodes[2].edges[0].direction, "S");

  EXPECT_EQ(g.edge_cost_px(0, 1), 4);
  EXPECT_EQ(g.edge_cost_px(1, 0), 4);
  EXPECT_EQ(g.edge_cost_px(1, 2), 3);
  EXPECT_EQ(g.edge_cost_px(2, 1), 3);
  EXPECT_EQ(g.edge_cost_px(0, 2), -1);
  EXPECT_EQ(g.edge_cost_px(2, 0), -1);
}

TEST(PatrolGraphTest, DefaultOriginIsZero) {
  Result<PatrolGraph> r = ParsePatrolGraph(Join(kBase), "t.graph");
  ASSERT_TRUE(r.ok()) << r.status().message();
  // node 2 (5,5): 0.25 + 5.5*0.5 = 3.0, -0.5 + 5.5*0.5 = 2.25
  EXPECT_DOUBLE_EQ(r->nodes[2].position.x, 3.0);
  EXPECT_DOUBLE_EQ(r->nodes[2].position.y, 2.25);
}

TEST(PatrolGraphTest, LayoutIsFreeFormAndNodesMayComeInAnyOrder) {
  // The same graph on a few lines, with node 2 listed before node 1.
  const std::string text =
      "3 10 8 0.5 0.25 -0.5\n"
      "0 1 2 1 1 E 4\n"
      "2 5 5 1\t1 S 3\r\n"
      "1 5 2 2 0 W 4 2 N 3";
  Result<PatrolGraph> r = ParsePatrolGraph(text, "c.graph");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->nodes[1].cell, (Cell{5, 2}));
  EXPECT_EQ(r->nodes[1].line, 4);
  EXPECT_EQ(r->nodes[2].cell, (Cell{5, 5}));
  EXPECT_EQ(r->nodes[2].line, 3);
  EXPECT_EQ(r->edge_cost_px(1, 2), 3);
  EXPECT_EQ(r->edge_cost_px(0, 1), 4);
}

TEST(PatrolGraphTest, AllEightDirectionWordsAreAccepted) {
  // A star: node 0 in the middle, one neighbour per direction.
  std::string text = "9 20 20 1 0 0\n0 10 10 8";
  const char* dirs[8] = {"N", "NE", "E", "SE", "S", "SW", "W", "NW"};
  for (int i = 0; i < 8; ++i) {
    text += ' ';
    text += std::to_string(i + 1);
    text += ' ';
    text += dirs[i];
    text += " 2";
  }
  text += '\n';
  // Leaf i + 1 at pixel (i, 0), pointing back the opposite way.
  for (int i = 0; i < 8; ++i) {
    text += std::to_string(i + 1);
    text += ' ';
    text += std::to_string(i);
    text += " 0 1 0 ";
    text += dirs[(i + 4) % 8];
    text += " 2\n";
  }
  Result<PatrolGraph> r = ParsePatrolGraph(text, "star.graph");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->nodes[0].edges.size(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(r->nodes[0].edges[i].direction, dirs[i]);
}

TEST(PatrolGraphTest, EdgeToMissingNode) {
  ExpectInvalid(ParsePatrolGraph(WithLine(12, "7"), "t.graph"),
                {"t.graph:12:", "does not exist"});
  ExpectInvalid(ParsePatrolGraph(WithLine(31, "3"), "t.graph"),
                {"t.graph:31:", "does not exist"});
  ExpectInvalid(ParsePatrolGraph(WithLine(20, "-1"), "t.graph"),
                {"t.graph:20:", "does not exist"});
}

TEST(PatrolGraphTest, EdgeToItself) {
  ExpectInvalid(ParsePatrolGraph(WithLine(12, "0"), "t.graph"), {"t.graph:12:"});
}

TEST(PatrolGraphTest, UnknownDirectionWord) {
  ExpectInvalid(ParsePatrolGraph(WithLine(13, "UP"), "t.graph"), {"t.graph:13:", "UP"});
  ExpectInvalid(ParsePatrolGraph(WithLine(24, "NNE"), "t.graph"), {"t.graph:24:", "NNE"});
}

TEST(PatrolGraphTest, AsymmetricEdge) {
  // Node 2 keeps no neighbours: 1 -> 2 (its neighbour id on line 23) has no
  // way back.
  std::vector<std::string> l(kBase.begin(), kBase.begin() + 29);
  l.push_back("0");  // L30: node 2's neighbour count
  ExpectInvalid(ParsePatrolGraph(Join(l), "t.graph"), {"t.graph:23:", "1 -> 2"});
}

TEST(PatrolGraphTest, MismatchedCosts) {
  // 1 -> 2 costs 5 (line 25), 2 -> 1 costs 3: reported at 1 -> 2's line 23,
  // the first of the pair in file order.
  ExpectInvalid(ParsePatrolGraph(WithLine(25, "5"), "t.graph"), {"t.graph:23:", "5", "3"});
}

TEST(PatrolGraphTest, DuplicateAndOutOfRangeIds) {
  ExpectInvalid(ParsePatrolGraph(WithLine(27, "1"), "t.graph"), {"t.graph:27:", "twice"});
  ExpectInvalid(ParsePatrolGraph(WithLine(27, "3"), "t.graph"), {"t.graph:27:"});
  ExpectInvalid(ParsePatrolGraph(WithLine(16, "-1"), "t.graph"), {"t.graph:16:"});
}

TEST(PatrolGraphTest, NodeOutsideTheImage) {
  // The image is 10 x 8: x in 0..9, y in 0..7. Reported at the node's line.
  ExpectInvalid(ParsePatrolGraph(WithLine(28, "10"), "t.graph"), {"t.graph:27:", "outside"});
  ExpectInvalid(ParsePatrolGraph(WithLine(29, "8"), "t.graph"), {"t.graph:27:", "outside"});
  ExpectInvalid(ParsePatrolGraph(WithLine(9, "-1"), "t.graph"), {"t.graph:8:", "outside"});
  // The last pixel inside is fine.
  std::vector<std::string> l = kBase;
  l[27] = "9";
  l[28] = "7";
  EXPECT_TRUE(ParsePatrolGraph(Join(l), "t.graph").ok());
}

TEST(PatrolGraphTest, TruncatedFile) {
  for (std::size_t keep : {32u, 30u, 27u, 10u, 3u, 0u}) {
    SCOPED_TRACE(keep);
    std::vector<std::string> l(kBase.begin(), kBase.begin() + keep);
    Result<PatrolGraph> r = ParsePatrolGraph(Join(l), "cut.graph");
    ExpectInvalid(r, {"cut.graph:", "end of file"});
  }
}

TEST(PatrolGraphTest, TrailingJunk) {
  std::vector<std::string> l = kBase;
  l.push_back("");
  l.push_back("junk");  // L35
  ExpectInvalid(ParsePatrolGraph(Join(l), "t.graph"), {"t.graph:35:", "junk"});
}

TEST(PatrolGraphTest, BadNumbers) {
  ExpectInvalid(ParsePatrolGraph(WithLine(1, "0"), "t.graph"), {"t.graph:1:"});
  ExpectInvalid(ParsePatrolGraph(WithLine(1, "three"), "t.graph"), {"t.graph:1:"});
  ExpectInvalid(ParsePatrolGraph(WithLine(2, "0"), "t.graph"), {"t.graph:"});
  ExpectInvalid(ParsePatrolGraph(WithLine(4, "-0.5"), "t.graph"), {"t.graph:4:", "resolution"});
  ExpectInvalid(ParsePatrolGraph(WithLine(4, "abc"), "t.graph"), {"t.graph:4:", "resolution"});
  ExpectInvalid(ParsePatrolGraph(WithLine(5, "nan"), "t.graph"), {"t.graph:5:"});
  ExpectInvalid(ParsePatrolGraph(WithLine(9, "1.5"), "t.graph"), {"t.graph:9:"});
  ExpectInvalid(ParsePatrolGraph(WithLine(14, "four"), "t.graph"), {"t.graph:14:"});
  ExpectInvalid(ParsePatrolGraph(WithLine(14, "-4"), "t.graph"), {"t.graph:14:"});
  // Node 0 claims 100 neighbours in a 3-node graph (more than 8 per node).
  ExpectInvalid(ParsePatrolGraph(WithLine(11, "100"), "t.graph"), {"t.graph:11:"});
}

TEST(PatrolGraphTest, RepeatedEdgeAtSameCostIsMergedWithOneWarning) {
  // Node 0 lists its edge to 1 twice (second time on lines 15-17, with
  // another direction word), as patrolling_sim's example.graph does.
  std::vector<std::string> l = kBase;
  l[10] = "2";  // L11: node 0 now has two neighbour entries
  l.insert(l.begin() + 14, {"1", "NE", "4"});
  Result<PatrolGraph> r = ParsePatrolGraph(Join(l), "rep.graph");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->nodes[0].edges.size(), 1u);
  EXPECT_EQ(r->nodes[0].edges[0].to, 1);
  EXPECT_EQ(r->nodes[0].edges[0].direction, "E");  // the first listing is kept
  EXPECT_EQ(r->nodes[1].edges.size(), 2u);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_TRUE(Contains(r->warnings[0], "rep.graph:15:"));
  // Every node moved down three lines after the insertion.
  EXPECT_EQ(r->nodes[1].line, 19);
}

TEST(PatrolGraphTest, RepeatedEdgeInATwoNodeGraphIsMergedToo) {
  // Node 0 lists its one real neighbour twice, so its neighbour count (2)
  // equals the vertex count. The repeat is the same harmless oddity as
  // above and must be merged, not refused as an impossible count.
  const std::string text =
      "2 10 10 1 0 0\n"
      "0 1 1 2 1 E 3 1 NE 3\n"
      "1 4 1 1 0 W 3\n";
  Result<PatrolGraph> r = ParsePatrolGraph(text, "two.graph");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->nodes[0].edges.size(), 1u);
  EXPECT_EQ(r->warnings.size(), 1u);
  EXPECT_EQ(r->edge_cost_px(0, 1), 3);
}

TEST(PatrolGraphTest, RepeatedEdgeAtAnotherCostIsAnError) {
  std::vector<std::string> l = kBase;
  l[10] = "2";
  l.insert(l.begin() + 14, {"1", "E", "5"});
  ExpectInvalid(ParsePatrolGraph(Join(l), "rep.graph"), {"rep.graph:15:", "twice"});
}

}  // namespace
}  // namespace vigil
