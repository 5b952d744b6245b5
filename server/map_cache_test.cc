// MapCache on the real maps: concurrent first loads build a map once and
// all get that one copy; a map that does not load is not kept; listing the
// maps (MapService) goes through the cache.
#include "server/map_cache.h"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <filesystem>
#include <thread>
#include <vector>

#include "server/services.h"

namespace vigil::server {
namespace {

TEST(MapCacheTest, ConcurrentFirstLoadsBuildTheMapOnceAndShareIt) {
  const MapCatalog catalog(MapCatalog::StandardSearchPath({VIGIL_SHARED_MAPS_DIR}));
  MapCache cache(catalog);
  constexpr int kCallers = 16;
  std::vector<std::shared_ptr<const MapBundle>> got(kCallers);
  std::vector<std::thread> callers;
  for (int i = 0; i < kCallers; ++i) {
    callers.emplace_back([&, i] {
      auto e = cache.Load("office");
      if (e.ok()) got[i] = e->bundle;
    });
  }
  for (std::thread& t : callers) t.join();
  EXPECT_EQ(cache.builds(), 1);
  for (int i = 0; i < kCallers; ++i) {
    ASSERT_NE(got[i], nullptr) << "caller " << i;
    EXPECT_EQ(got[i], got[0]) << "caller " << i << " got another copy";
  }
  ASSERT_TRUE(cache.Load("office").ok());
  EXPECT_EQ(cache.builds(), 1);
}

TEST(MapCacheTest, AMapThatDoesNotLoadIsTriedAgain) {
  const MapCatalog catalog(MapCatalog::StandardSearchPath({VIGIL_SHARED_MAPS_DIR}));
  MapCache cache(catalog);
  EXPECT_FALSE(cache.Load("atlantis").ok());
  EXPECT_FALSE(cache.Load("atlantis").ok());
  EXPECT_EQ(cache.builds(), 2);
}

// ListMaps (behind GET /api/v1/maps) lists the maps vigild runs: each is
// built once, by the first listing or any other first use, and a listing
// after that builds nothing (a build of the shipped maps costs a tenth of
// a second of CPU). The hashes it lists are those of the copies vigild
// runs and sends to workers.
TEST(MapCacheTest, ListingTheMapsBuildsEachOnceAndListsTheCopyVigildRuns) {
  spdlog::set_level(spdlog::level::off);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("vigil_map_listing_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  {
    ServerOptions o;
    o.db_path = (dir / "vigil.db").string();
    o.map_dirs = {VIGIL_SHARED_MAPS_DIR};
    auto store = ExperimentStore::Open(o.db_path);
    ASSERT_TRUE(store.ok()) << store.status().message();
    ServerState state(o, std::move(store).value());
    MapServiceImpl maps(state);
    ServerState::InProcessAdmission in_process;
    ASSERT_TRUE(state.Map("cumberland").ok());  // built before by another use
    const int before = state.MapBuilds();
    v1::ListMapsRequest req;
    v1::ListMapsResponse first, second;
    ASSERT_TRUE(maps.ListMaps(nullptr, &req, &first).ok());
    ASSERT_GE(first.maps_size(), 2);
    int loaded = 0;
    for (const v1::MapInfo& m : first.maps()) {
      if (!m.error().empty()) continue;
      ++loaded;
      EXPECT_EQ(m.sha256(), state.MapSha256(m.name())) << m.name();
    }
    ASSERT_GE(loaded, 2);
    EXPECT_EQ(state.MapBuilds(), before + first.maps_size() - 1) << "each map not built before, once";
    const int after_first = state.MapBuilds();
    for (int i = 0; i < 3; ++i) {
      second.Clear();
      ASSERT_TRUE(maps.ListMaps(nullptr, &req, &second).ok());
    }
    EXPECT_EQ(state.MapBuilds() - after_first, 3 * (first.maps_size() - loaded))
        << "only maps that failed are tried again";
    EXPECT_EQ(second.SerializeAsString(), first.SerializeAsString());
  }
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

}  // namespace
}  // namespace vigil::server
