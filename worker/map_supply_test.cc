// MapSupply: where a worker's maps come from, with a fake vigild (a Fetch
// over a "server" folder) and real folders for the local copy and the cache.
#include "worker/map_supply.h"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace vigil::worker {
namespace {

namespace fs = std::filesystem;

// A free 12 x 8 grid, three patrol nodes, one source.
void WriteTinyMap(const fs::path& dir, int grey = 254) {
  fs::create_directories(dir);
  std::string pgm = "P2\n12 8\n255\n";
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 12; ++x) {
      if (x > 0) pgm += ' ';
      pgm += std::to_string(x == 11 && y == 0 ? grey : 254);
    }
    pgm += "\n";
  }
  std::ofstream(dir / "t.pgm") << pgm;
  std::ofstream(dir / "t.yaml") << "image: t.pgm\nresolution: 0.5\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\n"
                                   "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  std::ofstream(dir / "t.graph") << "3 12 8 0.5 0 0\n0 1 1 1\n1 E 4\n1 5 1 2\n0 W 4\n2 N 5\n2 5 6 1\n1 S 5\n";
  std::ofstream(dir / "t.json") << R"({"occupancy": "t.yaml", "graph": "t.graph",
    "sources": [{"name": "open", "x": 0.4, "y": 4.6}]})";
}

class MapSupplyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    spdlog::set_level(std::getenv("VIGIL_TEST_DEBUG") ? spdlog::level::debug : spdlog::level::off);
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::temp_directory_path() / ("vigil_map_supply_" + std::to_string(getpid()) + "_" + info->name());
    fs::remove_all(root_);
    WriteTinyMap(root_ / "server");
    server_ = std::make_unique<MapCatalog>(std::vector<std::string>{(root_ / "server").string()});
    auto files = server_->ReadFiles("t");
    ASSERT_TRUE(files.ok()) << files.status().message();
    sha_ = MapContentSha256(files.value());
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  // vigild as the fake: its copy, its hash, and how often it was asked.
  MapSupply::Fetch Vigild() {
    return [this](const std::string& name, std::string* sha) -> Result<MapFileSet> {
      ++fetches_;
      if (!fetch_error_.ok()) return fetch_error_;
      auto files = server_->ReadFiles(name);
      if (!files.ok()) return Status::NotFound(files.status().message());
      *sha = sent_sha_.empty() ? MapContentSha256(files.value()) : sent_sha_;
      return files;
    };
  }

  fs::path root_;
  std::unique_ptr<MapCatalog> server_;
  std::string sha_, sent_sha_;
  Status fetch_error_ = Status::Ok();
  int fetches_ = 0;
};

TEST_F(MapSupplyTest, WithoutLocalMapsFetchesOnceAndChecksTheHash) {
  MapSupply maps({}, "", Vigild());
  MapFault fault = MapFault::kTrial;
  auto b = maps.Get("t", sha_, &fault);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(fault, MapFault::kNone);
  EXPECT_EQ(b.value()->sha256(), sha_);
  EXPECT_EQ(b.value()->files().yaml, "vigild:t/t.yaml");
  ASSERT_EQ(b.value()->sources().size(), 1u);
  // Once per map per process.
  auto again = maps.Get("t", sha_, &fault);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value(), b.value());
  EXPECT_EQ(fetches_, 1);
  EXPECT_EQ(maps.counts().fetched, 1);
}

TEST_F(MapSupplyTest, LocalCopyWithVigildsHashIsUsedWithoutAFetch) {
  WriteTinyMap(root_ / "local");
  MapSupply maps({(root_ / "local").string()}, "", Vigild());
  MapFault fault;
  auto b = maps.Get("t", sha_, &fault);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b.value()->sha256(), sha_);
  EXPECT_NE(b.value()->files().yaml.find("local"), std::string::npos) << b.value()->files().yaml;
  EXPECT_EQ(fetches_, 0);
  EXPECT_EQ(maps.counts().local, 1);
}

TEST_F(MapSupplyTest, LocalCopyWithAnotherHashIsNotUsed) {
  WriteTinyMap(root_ / "local", /*grey=*/200);  // one pixel differs: a different map
  MapSupply maps({(root_ / "local").string()}, "", Vigild());
  MapFault fault;
  auto b = maps.Get("t", sha_, &fault);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b.value()->sha256(), sha_);  // vigild's copy
  EXPECT_EQ(b.value()->files().yaml, "vigild:t/t.yaml");
  EXPECT_EQ(fetches_, 1);
  EXPECT_EQ(maps.counts().mismatches, 1);
  EXPECT_EQ(maps.counts().local, 0);
}

TEST_F(MapSupplyTest, WithoutAHashFromVigildTheLocalCopyIsTakenAsItIs) {
  WriteTinyMap(root_ / "local", /*grey=*/200);
  MapSupply maps({(root_ / "local").string()}, "", Vigild());
  MapFault fault;
  auto b = maps.Get("t", "", &fault);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_NE(b.value()->sha256(), sha_);
  EXPECT_EQ(fetches_, 0);
}

TEST_F(MapSupplyTest, ACopyThatDoesNotHashAsSentIsRefusedAsTheWorkersFault) {
  sent_sha_ = std::string(64, '0');  // bytes damaged on the way, say
  MapSupply maps({}, (root_ / "cache").string(), Vigild());
  MapFault fault;
  auto b = maps.Get("t", sha_, &fault);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(fault, MapFault::kWorker);
  EXPECT_NE(b.status().message().find("hashes to sha256 " + sha_), std::string::npos) << b.status().message();
  EXPECT_FALSE(fs::exists(root_ / "cache" / "t" / sha_)) << "a copy that failed its check was kept";
  // vigild's copy no longer the one its claim named (the map changed on the server).
  sent_sha_.clear();
  b = maps.Get("t", std::string(64, 'a'), &fault);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(fault, MapFault::kWorker);
  EXPECT_NE(b.status().message().find("its claim named"), std::string::npos) << b.status().message();
}

TEST_F(MapSupplyTest, AMapNobodyHasIsTheTrialsFaultAFailedFetchTheWorkers) {
  MapSupply maps({}, "", Vigild());
  MapFault fault;
  auto b = maps.Get("atlantis", "", &fault);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(fault, MapFault::kTrial);
  EXPECT_NE(b.status().message().find("map atlantis: fetching it from vigild: "), std::string::npos)
      << b.status().message();

  fetch_error_ = Status::IoError("UNAVAILABLE: connection refused");
  b = maps.Get("t", sha_, &fault);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(fault, MapFault::kWorker);
  // Not remembered: once vigild answers, the map comes.
  fetch_error_ = Status::Ok();
  b = maps.Get("t", sha_, &fault);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(fault, MapFault::kNone);

  EXPECT_EQ(maps.Get("../t", "", &fault).status().code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(fault, MapFault::kTrial);
  EXPECT_FALSE(maps.Get("t", "not-a-hash", &fault).ok());
  EXPECT_EQ(fault, MapFault::kWorker);
}

TEST_F(MapSupplyTest, TheCacheFolderSparesARestartedWorkerTheFetchAndIsRechecked) {
  const std::string cache = (root_ / "cache").string();
  {
    MapSupply first({}, cache, Vigild());
    MapFault fault;
    ASSERT_TRUE(first.Get("t", sha_, &fault).ok());
    EXPECT_EQ(fetches_, 1);
  }
  ASSERT_TRUE(fs::exists(root_ / "cache" / "t" / sha_ / "vigil-map.json"));
  {
    // A new process: from the cache, vigild not asked (it is not even up).
    fetch_error_ = Status::IoError("UNAVAILABLE");
    MapSupply second({}, cache, Vigild());
    MapFault fault;
    auto b = second.Get("t", sha_, &fault);
    ASSERT_TRUE(b.ok()) << b.status().message();
    EXPECT_EQ(b.value()->sha256(), sha_);
    EXPECT_EQ(second.counts().cache, 1);
    EXPECT_EQ(fetches_, 1);
  }
  // A cached file changed (or cut short): its hash no longer matches, so it
  // is fetched again and the cache mended.
  std::ofstream(root_ / "cache" / "t" / sha_ / "t.pgm", std::ios::app) << " 7";
  fetch_error_ = Status::Ok();
  {
    MapSupply third({}, cache, Vigild());
    MapFault fault;
    auto b = third.Get("t", sha_, &fault);
    ASSERT_TRUE(b.ok()) << b.status().message();
    EXPECT_EQ(third.counts().cache, 0);
    EXPECT_EQ(third.counts().fetched, 1);
  }
  MapSupply fourth({}, cache, Vigild());
  MapFault fault;
  ASSERT_TRUE(fourth.Get("t", sha_, &fault).ok());
  EXPECT_EQ(fourth.counts().cache, 1);
}

TEST_F(MapSupplyTest, ACacheFolderThatCannotBeWrittenIsAWarningNotAnError) {
  std::ofstream(root_ / "plain-file") << "x";
  MapSupply maps({}, (root_ / "plain-file" / "cache").string(), Vigild());  // ENOTDIR, even for root
  MapFault fault;
  auto b = maps.Get("t", sha_, &fault);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(maps.counts().fetched, 1);
}

}  // namespace
}  // namespace vigil::worker
