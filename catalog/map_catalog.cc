// Why the files are read whole into a MapFileSet before anything is parsed:
// the bytes read are the bytes hashed and built (BuildMapBundle), so a map
// loaded here and one fetched from vigild by its hash are the same map.
// Every error names the file (and, from the parsers, the line or node).
#include "catalog/map_catalog.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "core/map_yaml.h"

#ifndef VIGIL_BUILTIN_MAPS_DIR
#define VIGIL_BUILTIN_MAPS_DIR ""
#endif

namespace vigil {
namespace fs = std::filesystem;
namespace {


bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// DIR/file, then DIR/*/file (subfolders in name order, for determinism).
std::optional<fs::path> FindIn(const fs::path& dir, const std::string& file) {
  if (IsFile(dir / file)) return dir / file;
  std::error_code ec;
  std::vector<fs::path> subs;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_directory(ec)) subs.push_back(it->path());
  }
  std::sort(subs.begin(), subs.end());
  for (const fs::path& s : subs) {
    if (IsFile(s / file)) return s / file;
  }
  return std::nullopt;
}

std::optional<fs::path> FindOnPath(const std::vector<std::string>& path, const std::string& file) {
  for (const std::string& d : path) {
    if (auto p = FindIn(d, file)) return p;
  }
  return std::nullopt;
}

std::string Looked(const std::vector<std::string>& path) {
  std::string out;
  for (const auto& d : path) out += (out.empty() ? "" : ", ") + d;
  return out.empty() ? "(empty map path)" : out;
}

}  // namespace

MapCatalog::MapCatalog(std::vector<std::string> search_path) : path_(std::move(search_path)) {}

std::vector<std::string> MapCatalog::StandardSearchPath(const std::vector<std::string>& cli_dirs) {
  std::vector<std::string> out = cli_dirs;
  if (const char* env = std::getenv("VIGIL_MAP_PATH")) {
    std::string s = env;
    std::size_t start = 0;
    while (start <= s.size()) {
      std::size_t end = s.find(':', start);
      if (end == std::string::npos) end = s.size();
      if (end > start) out.push_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  if (std::string builtin = VIGIL_BUILTIN_MAPS_DIR; !builtin.empty()) out.push_back(builtin);
  return out;
}

std::vector<std::string> MapCatalog::ListNames() const {
  std::set<std::string> names;
  auto scan = [&](const fs::path& dir) {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const fs::path& p = it->path();
      if (!it->is_regular_file(ec)) continue;
      const std::string stem = p.stem().string();
      if (!IsValidMapName(stem)) continue;
      if (p.extension() == ".json") names.insert(stem);
      if (p.extension() == ".yaml" && IsFile(p.parent_path() / (stem + ".graph"))) {
        names.insert(stem);
      }
    }
  };
  for (const std::string& d : path_) {
    scan(d);
    std::error_code ec;
    for (fs::directory_iterator it(d, ec), end; !ec && it != end; it.increment(ec)) {
      if (it->is_directory(ec)) scan(it->path());
    }
  }
  return {names.begin(), names.end()};
}

Result<std::shared_ptr<const MapBundle>> MapCatalog::Load(const std::string& name) const {
  MapFiles where;
  Result<MapFileSet> files = ReadFiles(name, &where);
  if (!files.ok()) return files.status();
  return BuildMapBundle(files.value(), std::move(where));
}

Result<MapFileSet> MapCatalog::ReadFiles(const std::string& name, MapFiles* where_out) const {
  if (!IsValidMapName(name)) {
    return Status::InvalidArgument("map name '" + name.substr(0, 64) +
                                   "' is not a plain name (letters, digits, '_', '-', '.'); "
                                   "maps are addressed by name, never by path");
  }
  MapFileSet set;
  set.map = name;
  MapFiles files;
  auto read = [](const fs::path& p, MapFile& into) -> Status {
    Result<std::string> bytes = ReadFileBytes(p.string());
    if (!bytes.ok()) return bytes.status();
    into.name = p.filename().string();
    into.bytes = std::move(bytes).value();
    return Status::Ok();
  };
  std::vector<std::string> lookup = path_;
  if (auto sc = FindOnPath(path_, name + ".json")) {
    files.scenario = sc->string();
    set.scenario.emplace();
    if (Status s = read(*sc, *set.scenario); !s.ok()) return s;
    // Only the file names, to find the other files; BuildMapBundle parses
    // it again with everything else.
    Result<MapScenario> parsed = ParseMapScenario(set.scenario->bytes, files.scenario);
    if (!parsed.ok()) return parsed.status();
    lookup.insert(lookup.begin(), sc->parent_path().string());
    for (auto [file, dst, key] : {std::tuple{parsed->occupancy, &files.yaml, "occupancy"},
                                  std::tuple{parsed->graph, &files.graph, "graph"}}) {
      auto found = FindOnPath(lookup, file);
      if (!found) {
        return Status::NotFound(files.scenario + ": /" + key + ": '" + file +
                                "' not found on the map path (" + Looked(lookup) + ")");
      }
      *dst = found->string();
    }
  } else if (auto y = FindOnPath(path_, name + ".yaml")) {
    files.yaml = y->string();
    files.graph = (y->parent_path() / (name + ".graph")).string();
    if (!IsFile(files.graph)) {
      return Status::NotFound(files.yaml + ": no patrol graph '" + name + ".graph' beside it");
    }
  } else {
    return Status::NotFound("map '" + name + "' not found: no " + name + ".json or " + name +
                            ".yaml on the map path (" + Looked(path_) + ")");
  }

  if (Status s = read(files.yaml, set.yaml); !s.ok()) return s;
  // The YAML names the image, relative to its own folder.
  Result<MapYaml> yaml = ParseMapYaml(set.yaml.bytes, files.yaml);
  if (!yaml.ok()) return yaml.status();
  fs::path image = yaml->image;
  if (image.is_relative()) image = fs::path(files.yaml).parent_path() / image;
  files.image = image.string();
  if (!IsFile(image)) {
    return Status::NotFound(files.yaml + ":" + std::to_string(yaml->image_line) + ": image '" +
                            yaml->image + "' not found (looked for " + files.image + ")");
  }
  if (Status s = read(image, set.image); !s.ok()) return s;
  if (Status s = read(files.graph, set.graph); !s.ok()) return s;
  if (where_out != nullptr) *where_out = std::move(files);
  return set;
}

Result<std::string> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::IoError(path + ": read failed");
  return ss.str();
}

}  // namespace vigil
