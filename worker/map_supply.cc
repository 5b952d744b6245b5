// MapSupply design.
//
// Every source of a map is reduced to the same thing — a MapFileSet, bytes
// and names — and every bundle is built from one by BuildMapBundle, so a
// map is the same map whichever way it came, and its hash is computed the
// same way everywhere (MapContentSha256). The hash is checked before a
// local or cached copy is parsed at all: a copy with other bytes is never
// run, however well it parses.
//
// The cache folder needs no fsync: a file cut short by a crash or a power
// loss fails the hash check at the next load and is fetched again.
#include "worker/map_supply.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace vigil::worker {
namespace {

namespace fs = std::filesystem;

constexpr const char* kManifest = "vigil-map.json";

std::string Short(const std::string& sha) { return sha.empty() ? "(none)" : sha; }


Status WriteWhole(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  if (!out) return Status::IoError(p.string() + ": cannot create: " + std::strerror(errno));
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return Status::IoError(p.string() + ": write failed: " + std::strerror(errno));
  return Status::Ok();
}

// The files of a set with their roles, in hash order.
std::vector<std::pair<const char*, const MapFile*>> Roles(const MapFileSet& f) {
  std::vector<std::pair<const char*, const MapFile*>> out;
  if (f.scenario) out.emplace_back("scenario", &*f.scenario);
  out.emplace_back("yaml", &f.yaml);
  out.emplace_back("image", &f.image);
  out.emplace_back("graph", &f.graph);
  return out;
}

std::size_t Bytes(const MapFileSet& f) {
  std::size_t n = 0;
  for (const auto& [role, file] : Roles(f)) n += file->bytes.size();
  return n;
}

}  // namespace

MapSupply::MapSupply(std::vector<std::string> map_path, std::string cache_dir, Fetch fetch)
    : local_(map_path), has_local_(!map_path.empty()), cache_dir_(std::move(cache_dir)), fetch_(std::move(fetch)) {}

MapSupply::Counts MapSupply::counts() const {
  std::lock_guard lock(mu_);
  return counts_;
}

Result<std::shared_ptr<const MapBundle>> MapSupply::Get(const std::string& name, const std::string& sha256,
                                                        MapFault* fault) {
  *fault = MapFault::kNone;
  if (!IsValidMapName(name)) {
    *fault = MapFault::kTrial;
    return Status::InvalidArgument("map: '" + name.substr(0, 64) + "' is not a map name");
  }
  if (!sha256.empty() && !IsSha256Hex(sha256)) {
    *fault = MapFault::kWorker;
    return Status::InvalidArgument("map " + name + ": vigild gave '" + sha256.substr(0, 80) +
                                   "' as its content hash, which is not a SHA-256");
  }
  std::lock_guard lock(mu_);
  if (sha256.empty()) {
    if (auto it = latest_.find(name); it != latest_.end()) return it->second;
  } else if (auto it = loaded_.find({name, sha256}); it != loaded_.end()) {
    return it->second;
  }
  auto b = Load(name, sha256, fault);
  if (b.ok()) {
    loaded_[{name, b.value()->sha256()}] = b.value();
    latest_[name] = b.value();
  }
  return b;
}

Result<std::shared_ptr<const MapBundle>> MapSupply::Load(const std::string& name, const std::string& sha256,
                                                         MapFault* fault) {
  std::string why_not_local;  // for the error, when nothing else works either
  if (has_local_) {
    MapFiles where;
    Result<MapFileSet> files = local_.ReadFiles(name, &where);
    if (files.ok()) {
      const std::string local_sha = MapContentSha256(files.value());
      const std::string copy = where.scenario.empty() ? where.yaml : where.scenario;
      if (sha256.empty() || local_sha == sha256) {
        auto b = BuildMapBundle(files.value(), std::move(where));
        if (b.ok()) {
          ++counts_.local;
          spdlog::info("map {}: the local copy at {} (sha256 {}{})", name, copy, local_sha,
                       sha256.empty() ? "; vigild has no copy to compare it with" : ", as vigild's");
          return b;
        }
        if (!sha256.empty()) {  // vigild runs these very bytes: this cannot fail but for memory
          *fault = MapFault::kWorker;
          return b.status();
        }
        spdlog::warn("map {}: the local copy does not load ({}); asking vigild", name, b.status().message());
        why_not_local = "the local copy does not load: " + b.status().message() + "; ";
      } else {
        ++counts_.mismatches;
        if (warned_.insert({name, local_sha}).second) {
          spdlog::warn("map {}: the local copy at {} has sha256 {}, but vigild's has sha256 {}; using vigild's copy "
                       "(the local one differs from what the server runs)",
                       name, copy, local_sha, sha256);
        }
      }
    } else if (files.status().code() != Status::Code::kNotFound) {
      spdlog::warn("map {}: the local copy cannot be read ({}); asking vigild", name, files.status().message());
      why_not_local = "the local copy cannot be read: " + files.status().message() + "; ";
    } else {
      why_not_local = "not on this worker's map path; ";
    }
  }
  if (!cache_dir_.empty() && !sha256.empty()) {
    auto b = FromCache(name, sha256);
    if (b.ok()) {
      ++counts_.cache;
      spdlog::info("map {}: from the cache folder {} (sha256 {})", name, cache_dir_, sha256);
      return b;
    }
  }

  std::string sent_sha;
  Result<MapFileSet> got = fetch_(name, &sent_sha);
  if (!got.ok()) {
    *fault = got.status().code() == Status::Code::kNotFound ? MapFault::kTrial : MapFault::kWorker;
    return got.status().WithPrefix("map " + name + ": " + why_not_local + "fetching it from vigild: ");
  }
  const std::string actual = MapContentSha256(got.value());
  if (actual != sent_sha) {
    *fault = MapFault::kWorker;
    return Status::InvalidArgument("map " + name + ": the copy from vigild hashes to sha256 " + actual +
                                   ", not to the " + Short(sent_sha) + " vigild sent with it; not used");
  }
  if (!sha256.empty() && actual != sha256) {
    *fault = MapFault::kWorker;
    return Status::InvalidArgument("map " + name + ": vigild's copy has sha256 " + actual + ", not the " + sha256 +
                                   " its claim named (did the map change on the server?)");
  }
  MapFiles where;
  if (got->scenario) where.scenario = "vigild:" + name + "/" + got->scenario->name;
  where.yaml = "vigild:" + name + "/" + got->yaml.name;
  where.image = "vigild:" + name + "/" + got->image.name;
  where.graph = "vigild:" + name + "/" + got->graph.name;
  auto b = BuildMapBundle(got.value(), std::move(where));
  if (!b.ok()) {
    *fault = MapFault::kWorker;
    return b.status().WithPrefix("map " + name + ": vigild's copy does not load here: ");
  }
  ++counts_.fetched;
  spdlog::info("map {}: fetched from vigild ({} bytes, sha256 {})", name, Bytes(got.value()), actual);
  if (!cache_dir_.empty()) Keep(got.value(), actual);
  return b;
}

Result<std::shared_ptr<const MapBundle>> MapSupply::FromCache(const std::string& name, const std::string& sha256) {
  const fs::path dir = fs::path(cache_dir_) / name / sha256;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Status::NotFound(dir.string() + ": not cached");
  auto fail = [&](const std::string& why) {
    spdlog::warn("map {}: the cached copy in {} is not usable ({}); fetching it again", name, dir.string(), why);
    return Status::InvalidArgument(why);
  };
  Result<std::string> text = ReadFileBytes((dir / kManifest).string());
  if (!text.ok()) return fail(text.status().message());
  MapFileSet set;
  set.map = name;
  try {
    const nlohmann::json j = nlohmann::json::parse(text.value());
    for (const auto& f : j.at("files")) {
      const std::string role = f.at("role").get<std::string>(), file = f.at("name").get<std::string>();
      if (!IsBareFileName(file)) return fail("the manifest names '" + file + "'");
      Result<std::string> bytes = ReadFileBytes((dir / file).string());
      if (!bytes.ok()) return fail(bytes.status().message());
      MapFile* into = role == "scenario" ? &set.scenario.emplace()
                      : role == "yaml"   ? &set.yaml
                      : role == "image"  ? &set.image
                      : role == "graph"  ? &set.graph
                                         : nullptr;
      if (into == nullptr) return fail("the manifest has a file of role '" + role + "'");
      into->name = file;
      into->bytes = std::move(bytes).value();
    }
  } catch (const nlohmann::json::exception& e) {
    return fail(std::string(kManifest) + ": " + e.what());
  }
  const std::string actual = MapContentSha256(set);
  if (actual != sha256) return fail("its files hash to sha256 " + actual);
  MapFiles where;
  if (set.scenario) where.scenario = (dir / set.scenario->name).string();
  where.yaml = (dir / set.yaml.name).string();
  where.image = (dir / set.image.name).string();
  where.graph = (dir / set.graph.name).string();
  auto b = BuildMapBundle(set, std::move(where));
  if (!b.ok()) return fail(b.status().message());
  return b;
}

void MapSupply::Keep(const MapFileSet& files, const std::string& sha256) {
  static std::atomic<int> serial{0};
  const fs::path parent = fs::path(cache_dir_) / files.map;
  const fs::path final_dir = parent / sha256;
  const fs::path tmp = parent / (".part-" + sha256.substr(0, 12) + "-" + std::to_string(getpid()) + "-" +
                                 std::to_string(serial++));
  auto fail = [&](const std::string& why) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    spdlog::warn("map {}: cannot keep it in the cache folder {} ({}); it runs from memory, and a restarted "
                 "worker fetches it again",
                 files.map, cache_dir_, why);
  };
  std::error_code ec;
  fs::create_directories(tmp, ec);
  if (ec) return fail(tmp.string() + ": " + ec.message());
  nlohmann::json manifest = {{"map", files.map}, {"sha256", sha256}, {"files", nlohmann::json::array()}};
  for (const auto& [role, f] : Roles(files)) {
    if (Status s = WriteWhole(tmp / f->name, f->bytes); !s.ok()) return fail(s.message());
    manifest["files"].push_back({{"role", role}, {"name", f->name}});
  }
  if (Status s = WriteWhole(tmp / kManifest, manifest.dump(2) + "\n"); !s.ok()) return fail(s.message());
  // A copy already there failed its hash check (or another worker sharing
  // the folder just put the same bytes there): replace it.
  fs::remove_all(final_dir, ec);
  fs::rename(tmp, final_dir, ec);
  if (ec) {
    std::error_code there;
    if (fs::is_directory(final_dir, there)) {  // another worker won the race with the same bytes
      fs::remove_all(tmp, ec);
      return;
    }
    return fail(final_dir.string() + ": " + ec.message());
  }
  spdlog::info("map {}: kept in {}", files.map, final_dir.string());
}

}  // namespace vigil::worker
