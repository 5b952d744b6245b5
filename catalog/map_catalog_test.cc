// MapCatalog against real files: the map search path, scenario files, and
// every kind of broken map a user can hand it. Each broken-input test checks
// that the error names the file and the line or node, so a person can go
// straight to the mistake.
#include "catalog/map_catalog.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <string>

#include "tests/test_util.h"

namespace vigil {
namespace {

using test_util::ScratchDir;

// A 20 x 10 room at 0.5 m per cell: free (254) inside a 1-cell border wall
// (0), with a wall stub in column 10 from the top down to row 5.
std::string RoomPgm() {
  std::string px;
  for (int row = 0; row < 10; ++row) {
    for (int x = 0; x < 20; ++x) {
      const bool border = row == 0 || row == 9 || x == 0 || x == 19;
      const bool stub = x == 10 && row <= 5;
      px += static_cast<char>(border || stub ? 0 : 254);
    }
  }
  return "P5\n# a test room\n20 10\n255\n" + px;
}

const char* kYaml =
    "image: room.pgm\n"
    "resolution: 0.5\n"
    "origin: [0.0, 0.0, 0.0]\n"
    "negate: 0  # comment\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.196";  // no trailing newline, as patrolling_sim's

// Three nodes in a line along grid row y = 2 (image row 7), below the stub.
std::string Graph(const std::string& node2 = "2\n15\n2\n1\n1\nW\n8\n") {
  return "3\n20\n10\n0.5\n0\n0\n\n"
         "0\n3\n2\n1\n1\nE\n4\n\n"
         "1\n7\n2\n2\n0\nW\n4\n2\nE\n8\n\n" +
         node2;
}

const char* kScenario = R"({
  "name": "room",
  "occupancy": "room.yaml",
  "graph": "room.graph",
  "sources": [
    {"name": "left", "x": 2.25, "y": 3.25, "note": "left half"},
    {"name": "right", "x": 8.25, "y": 3.25}
  ]
})";

class MapCatalogTest : public ::testing::Test {
 protected:
  void WriteRoom(const std::string& graph = Graph(), const std::string& scenario = kScenario) {
    dir_.Write("room/room.pgm", RoomPgm());
    dir_.Write("room/room.yaml", kYaml);
    graph_ = dir_.Write("room/room.graph", graph);
    scenario_ = dir_.Write("room.json", scenario);
  }
  Status LoadError(const std::string& name = "room") {
    auto r = MapCatalog({dir_.str()}).Load(name);
    EXPECT_FALSE(r.ok()) << "expected " << name << " to be refused";
    return r.status();
  }

  ScratchDir dir_;
  std::string graph_, scenario_;
};

TEST_F(MapCatalogTest, LoadsScenarioWithFilesInSubfolder) {
  WriteRoom();
  auto r = MapCatalog({dir_.str()}).Load("room");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const MapBundle& b = *r.value();
  EXPECT_EQ(b.grid().width(), 20);
  EXPECT_EQ(b.grid().height(), 10);
  EXPECT_EQ(b.graph().size(), 3);
  // Node 2 at pixel (15, 2): centre (15.5 * 0.5, 2.5 * 0.5).
  EXPECT_DOUBLE_EQ(b.graph().nodes[2].position.x, 7.75);
  EXPECT_DOUBLE_EQ(b.graph().nodes[2].position.y, 1.25);
  EXPECT_DOUBLE_EQ(b.graph().nodes[1].edges[1].cost_m, 4.0);
  ASSERT_EQ(b.sources().size(), 2u);
  EXPECT_EQ(b.sources()[0].name, "left");
  EXPECT_EQ(b.sources()[0].note, "left half");
  EXPECT_EQ(b.sources()[1].cell, (Cell{16, 6}));
  // The stub wall: image row 5 is grid y = 4, and the image's top row y = 9.
  EXPECT_TRUE(b.grid().occupied({10, 4}));
  EXPECT_TRUE(b.grid().free({10, 3}));
  EXPECT_EQ(b.files().scenario, scenario_);
}

TEST_F(MapCatalogTest, BareYamlAndGraphLoadWithoutSources) {
  dir_.Write("room.pgm", RoomPgm());
  dir_.Write("room.yaml", kYaml);
  dir_.Write("room.graph", Graph());
  auto r = MapCatalog({dir_.str()}).Load("room");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r.value()->sources().empty());
  EXPECT_TRUE(r.value()->files().scenario.empty());
}

TEST_F(MapCatalogTest, ScenarioFindsMapFilesInAnotherFolderOfThePath) {
  ScratchDir data;  // the map files, as patrolling_sim's live apart from maps/
  data.Write("room/room.pgm", RoomPgm());
  data.Write("room/room.yaml", kYaml);
  data.Write("room/room.graph", Graph());
  ScratchDir scenarios;
  scenarios.Write("room.json", kScenario);
  // The scenario wins even though the bare map comes first on the path.
  auto r = MapCatalog({data.str(), scenarios.str()}).Load("room");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value()->sources().size(), 2u);
  // Without the data folder the scenario's files are missing, and it says where it looked.
  auto missing = MapCatalog({scenarios.str()}).Load("room");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("/occupancy: 'room.yaml' not found"), std::string::npos)
      << missing.status().message();
  EXPECT_EQ(missing.status().code(), Status::Code::kNotFound);
}

TEST_F(MapCatalogTest, SearchPathOrderAndEnvironment) {
  ScratchDir a, b;
  a.Write("one/one.pgm", RoomPgm());
  a.Write("one/one.yaml", std::string(kYaml).replace(0, 15, "image: one.pgm\n"));
  a.Write("one/one.graph", Graph());
  b.Write("two.pgm", RoomPgm());
  b.Write("two.yaml", std::string(kYaml).replace(0, 15, "image: two.pgm\n"));
  b.Write("two.graph", Graph());

  ::setenv("VIGIL_MAP_PATH", (a.str() + "::" + b.str()).c_str(), 1);
  const auto path = MapCatalog::StandardSearchPath({"/cli/first"});
  ::unsetenv("VIGIL_MAP_PATH");
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path[0], "/cli/first");
  EXPECT_EQ(path[1], a.str());
  EXPECT_EQ(path[2], b.str());  // the empty entry between '::' is skipped

  MapCatalog cat({a.str(), b.str()});
  const auto names = cat.ListNames();
  EXPECT_EQ(names, (std::vector<std::string>{"one", "two"}));
  EXPECT_TRUE(cat.Load("one").ok());
  EXPECT_TRUE(cat.Load("two").ok());
  auto none = cat.Load("three");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), Status::Code::kNotFound);
  EXPECT_NE(none.status().message().find(a.str()), std::string::npos);
}

TEST_F(MapCatalogTest, NamesThatLookLikePathsAreRefused) {
  WriteRoom();
  for (const std::string bad : {"../room", "/etc/passwd", "room/room", "..", "", "a b"}) {
    auto r = MapCatalog({dir_.str()}).Load(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument) << bad;
    EXPECT_NE(r.status().message().find("never by path"), std::string::npos);
  }
}

// --- broken inputs -------------------------------------------------------

TEST_F(MapCatalogTest, TruncatedPgm) {
  WriteRoom();
  const std::string pgm = RoomPgm();
  const std::string file = dir_.Write("room/room.pgm", pgm.substr(0, pgm.size() - 30));
  const Status s = LoadError();
  EXPECT_NE(s.message().find(file + ": truncated pixel data"), std::string::npos) << s.message();
}

TEST_F(MapCatalogTest, WrongMagicNumber) {
  WriteRoom();
  const std::string file = dir_.Write("room/room.pgm", "P6\n20 10\n255\n" + std::string(600, 'x'));
  const Status s = LoadError();
  EXPECT_NE(s.message().find(file + ":1: unsupported image format 'P6'"), std::string::npos)
      << s.message();
}

TEST_F(MapCatalogTest, YamlWithoutResolution) {
  WriteRoom();
  const std::string file =
      dir_.Write("room/room.yaml", "image: room.pgm\norigin: [0, 0, 0]\noccupied_thresh: 0.65\n"
                                   "free_thresh: 0.196\n");
  const Status s = LoadError();
  EXPECT_NE(s.message().find(file + ": missing required key 'resolution'"), std::string::npos)
      << s.message();
}

TEST_F(MapCatalogTest, ImageFileMissing) {
  WriteRoom();
  const std::string file =
      dir_.Write("room/room.yaml", std::string(kYaml).replace(0, 15, "image: gone.pgm\n"));
  const Status s = LoadError();
  EXPECT_EQ(s.code(), Status::Code::kNotFound);
  EXPECT_NE(s.message().find(file + ":1: image 'gone.pgm' not found"), std::string::npos)
      << s.message();
}

TEST_F(MapCatalogTest, GraphNodeOutsideImage) {
  WriteRoom(Graph("2\n25\n2\n1\n1\nW\n8\n"));
  const Status s = LoadError();
  EXPECT_NE(s.message().find(graph_ + ":27: node 2: pixel (25, 2) lies outside the 20 x 10 image"),
            std::string::npos)
      << s.message();
}

TEST_F(MapCatalogTest, GraphNodeOnOccupiedCell) {
  WriteRoom(Graph("2\n10\n5\n1\n1\nW\n8\n"));  // on the wall stub
  const Status s = LoadError();
  EXPECT_NE(s.message().find(graph_ + ":27: node 2 at pixel (10, 5) lies on an occupied cell"),
            std::string::npos)
      << s.message();
}

TEST_F(MapCatalogTest, EdgeToMissingNode) {
  WriteRoom(Graph("2\n15\n2\n2\n1\nW\n8\n7\nN\n3\n"));
  const Status s = LoadError();
  EXPECT_NE(s.message().find(graph_ + ":34: node 2: edge to node 7, which does not exist"),
            std::string::npos)
      << s.message();
}

TEST_F(MapCatalogTest, DisconnectedGraph) {
  // Node 2 keeps its place but loses its edges, and node 1 its edge to 2.
  const std::string g = "3\n20\n10\n0.5\n0\n0\n\n"
                        "0\n3\n2\n1\n1\nE\n4\n\n"
                        "1\n7\n2\n1\n0\nW\n4\n\n"
                        "2\n15\n2\n0\n";
  WriteRoom(g);
  const Status s = LoadError();
  EXPECT_NE(s.message().find(graph_ + ":24: the patrol graph is disconnected: node 2"),
            std::string::npos)
      << s.message();
}

TEST_F(MapCatalogTest, SourceInsideAWall) {
  WriteRoom(Graph(), R"({"occupancy": "room.yaml", "graph": "room.graph",
    "sources": [{"name": "ok", "x": 2.25, "y": 3.25}, {"name": "walled", "x": 5.1, "y": 3.9}]})");
  const Status s = LoadError();
  EXPECT_NE(s.message().find(scenario_ + ": /sources/1 (source 'walled') (5.10, 3.90): lies on an "
                                         "occupied cell"),
            std::string::npos)
      << s.message();
}

TEST_F(MapCatalogTest, SourceOutsideTheMap) {
  WriteRoom(Graph(), R"({"occupancy": "room.yaml", "graph": "room.graph",
    "sources": [{"name": "far", "x": 12.0, "y": 1.0}]})");
  const Status s = LoadError();
  EXPECT_NE(s.message().find(scenario_ + ": /sources/0 (source 'far') (12.00, 1.00): lies outside "
                                         "the map"),
            std::string::npos)
      << s.message();
}

TEST_F(MapCatalogTest, BrokenScenarioJsonNamesLineAndColumn) {
  WriteRoom(Graph(), "{\n  \"occupancy\": \"room.yaml\",\n  \"graph\": \n}");
  const Status s = LoadError();
  EXPECT_NE(s.message().find(scenario_ + ":4:"), std::string::npos) << s.message();
  WriteRoom(Graph(), R"({"occupancy": "room.yaml", "graph": "room.graph", "sources": [{"name": "a", "x": "1", "y": 2}]})");
  const Status t = LoadError();
  EXPECT_NE(t.message().find(scenario_ + ": /sources/0/x: required, a number"), std::string::npos)
      << t.message();
  WriteRoom(Graph(), R"({"occupancy": "../room.yaml", "graph": "room.graph"})");
  const Status u = LoadError();
  EXPECT_NE(u.message().find("/occupancy: must be a bare file name"), std::string::npos)
      << u.message();
}

}  // namespace
}  // namespace vigil
