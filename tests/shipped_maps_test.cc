// Every map vigil is meant to run on loads and validates: patrolling_sim's
// maps read from ../shared (never copied), and the project's own maps/.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "catalog/map_catalog.h"
#include "core/signal_map.h"

namespace vigil {
namespace {

MapCatalog Catalog() { return MapCatalog({VIGIL_SHARED_MAPS_DIR, VIGIL_PROJECT_MAPS_DIR}); }

TEST(ShippedMaps, EveryPatrollingSimMapLoadsAndValidates) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(VIGIL_SHARED_MAPS_DIR)) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    auto b = Catalog().Load(name);
    ASSERT_TRUE(b.ok()) << name << ": " << b.status().message();
    const MapBundle& m = *b.value();
    EXPECT_GT(m.graph().size(), 1) << name;
    // Every node's cell is free and reaches node 0's (AssembleMapBundle's
    // promise, checked here independently of how it was checked there).
    for (const PatrolNode& n : m.graph().nodes) {
      EXPECT_TRUE(m.grid().free(n.cell)) << name << " node " << n.id;
      EXPECT_TRUE(m.free_space().connected(n.cell, m.graph().nodes[0].cell)) << name;
    }
    ++count;
  }
  EXPECT_EQ(count, 6) << "expected patrolling_sim's six maps in " VIGIL_SHARED_MAPS_DIR;
}

TEST(ShippedMaps, CumberlandScenarioNamesThreeSourcesOnTheSharedFiles) {
  auto b = Catalog().Load("cumberland");
  ASSERT_TRUE(b.ok()) << b.status().message();
  const MapBundle& m = *b.value();
  EXPECT_EQ(m.grid().width(), 688);
  EXPECT_EQ(m.grid().height(), 499);
  EXPECT_DOUBLE_EQ(m.grid().resolution(), 0.075);
  EXPECT_EQ(m.graph().size(), 40);
  EXPECT_NE(m.files().scenario.find("maps/cumberland.json"), std::string::npos);
  EXPECT_NE(m.files().graph.find("patrolling_sim/cumberland/cumberland.graph"), std::string::npos);
  ASSERT_EQ(m.sources().size(), 3u);
  EXPECT_NE(m.FindSource("open"), nullptr);
  EXPECT_NE(m.FindSource("corner"), nullptr);
  EXPECT_NE(m.FindSource("obstructed"), nullptr);
}

TEST(ShippedMaps, OfficeMapIsAnOfficeOfTheAgreedSize) {
  auto b = Catalog().Load("office");
  ASSERT_TRUE(b.ok()) << b.status().message();
  const MapBundle& m = *b.value();
  const double w = m.grid().width() * m.grid().resolution();
  const double h = m.grid().height() * m.grid().resolution();
  EXPECT_GE(std::max(w, h), 30.0);
  EXPECT_LE(std::max(w, h), 50.0);
  EXPECT_GE(m.graph().size(), 30);
  EXPECT_LE(m.graph().size(), 50);
  ASSERT_EQ(m.sources().size(), 3u);
  // The three sources differ in propagation as the paper asks: from the
  // patrol nodes, the obstructed one is behind more walls than the open one.
  auto walls_from_nodes = [&](const char* name) {
    auto sm = SignalMap::Compute(m.grid(), m.grid().cell_center(m.FindSource(name)->cell));
    EXPECT_TRUE(sm.ok());
    double sum = 0;
    for (const PatrolNode& n : m.graph().nodes) sum += sm->walls(n.cell);
    return sum / m.graph().size();
  };
  EXPECT_GT(walls_from_nodes("obstructed"), walls_from_nodes("open"));
}

}  // namespace
}  // namespace vigil
