// MapCache on the real maps: concurrent first loads build a map once and
// all get that one copy; a map that does not load is not kept.
#include "server/map_cache.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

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

}  // namespace
}  // namespace vigil::server
