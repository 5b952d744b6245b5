#include "core/map_catalog.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "core/map_yaml.h"
#include "core/patrol_graph.h"
#include "core/pgm_image.h"

#ifndef VIGIL_BUILTIN_MAPS_DIR
#define VIGIL_BUILTIN_MAPS_DIR ""
#endif

namespace vigil {
namespace fs = std::filesystem;
namespace {

Result<std::string> ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return Status::IoError(p.string() + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::IoError(p.string() + ": read failed");
  return ss.str();
}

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

std::string LineCol(const std::string& text, std::size_t byte) {
  int line = 1, col = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return std::to_string(line) + ":" + std::to_string(col);
}

bool IsBareFileName(const std::string& f) {
  return !f.empty() && f.find('/') == std::string::npos && f != "." && f != "..";
}

struct Scenario {
  std::string description;
  std::string occupancy;
  std::string graph;
  std::vector<SourceSpec> sources;
};

Result<Scenario> ParseScenario(const std::string& text, const std::string& file) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return Status::InvalidArgument(file + ":" + LineCol(text, e.byte) + ": not valid JSON");
  }
  auto err = [&](const std::string& ptr, const std::string& msg) {
    return Status::InvalidArgument(file + ": " + ptr + ": " + msg);
  };
  if (!j.is_object()) return err("/", "a scenario must be a JSON object");
  static const std::set<std::string> known = {"name", "description", "occupancy", "graph",
                                              "sources"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!known.count(it.key())) return err("/" + it.key(), "unknown key");
  }
  Scenario s;
  for (auto [key, dst] : {std::pair{"occupancy", &s.occupancy}, std::pair{"graph", &s.graph}}) {
    if (!j.contains(key)) return err(std::string("/") + key, "required");
    if (!j[key].is_string() || !IsBareFileName(j[key].get<std::string>())) {
      return err(std::string("/") + key, "must be a bare file name such as \"office.yaml\"");
    }
    *dst = j[key].get<std::string>();
  }
  if (j.contains("description")) {
    if (!j["description"].is_string()) return err("/description", "must be a string");
    s.description = j["description"].get<std::string>();
  }
  if (j.contains("sources")) {
    const auto& src = j["sources"];
    if (!src.is_array()) return err("/sources", "must be a list");
    for (std::size_t i = 0; i < src.size(); ++i) {
      const std::string ptr = "/sources/" + std::to_string(i);
      const auto& o = src[i];
      if (!o.is_object()) return err(ptr, "must be an object with name, x, y");
      for (auto it = o.begin(); it != o.end(); ++it) {
        if (it.key() != "name" && it.key() != "x" && it.key() != "y" && it.key() != "note") {
          return err(ptr + "/" + it.key(), "unknown key");
        }
      }
      if (!o.contains("name") || !o["name"].is_string() || o["name"].get<std::string>().empty()) {
        return err(ptr + "/name", "required, a non-empty string");
      }
      SourceSpec spec;
      spec.name = o["name"].get<std::string>();
      for (auto [key, dst] : {std::pair{"x", &spec.position.x}, std::pair{"y", &spec.position.y}}) {
        if (!o.contains(key) || !o[key].is_number()) {
          return err(ptr + "/" + key, "required, a number of metres");
        }
        *dst = o[key].get<double>();
      }
      if (o.contains("note")) {
        if (!o["note"].is_string()) return err(ptr + "/note", "must be a string");
        spec.note = o["note"].get<std::string>();
      }
      spec.where = file + ": " + ptr;
      s.sources.push_back(std::move(spec));
    }
  }
  return s;
}

std::string Looked(const std::vector<std::string>& path) {
  std::string out;
  for (const auto& d : path) out += (out.empty() ? "" : ", ") + d;
  return out.empty() ? "(empty map path)" : out;
}

}  // namespace

bool IsValidMapName(const std::string& name) {
  if (name.empty() || name.size() > 128 || name == "." || name == "..") return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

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
  if (!IsValidMapName(name)) {
    return Status::InvalidArgument("map name '" + name.substr(0, 64) +
                                   "' is not a plain name (letters, digits, '_', '-', '.'); "
                                   "maps are addressed by name, never by path");
  }
  MapFiles files;
  Scenario scenario;
  std::vector<std::string> lookup = path_;
  if (auto sc = FindOnPath(path_, name + ".json")) {
    files.scenario = sc->string();
    Result<std::string> text = ReadFile(*sc);
    if (!text.ok()) return text.status();
    Result<Scenario> parsed = ParseScenario(text.value(), files.scenario);
    if (!parsed.ok()) return parsed.status();
    scenario = std::move(parsed).value();
    lookup.insert(lookup.begin(), sc->parent_path().string());
    for (auto [file, dst, key] : {std::tuple{scenario.occupancy, &files.yaml, "occupancy"},
                                  std::tuple{scenario.graph, &files.graph, "graph"}}) {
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

  Result<std::string> yaml_text = ReadFile(files.yaml);
  if (!yaml_text.ok()) return yaml_text.status();
  Result<MapYaml> yaml = ParseMapYaml(yaml_text.value(), files.yaml);
  if (!yaml.ok()) return yaml.status();
  fs::path image = yaml->image;
  if (image.is_relative()) image = fs::path(files.yaml).parent_path() / image;
  files.image = image.string();
  if (!IsFile(image)) {
    return Status::NotFound(files.yaml + ":" + std::to_string(yaml->image_line) + ": image '" +
                            yaml->image + "' not found (looked for " + files.image + ")");
  }
  Result<std::string> pgm_text = ReadFile(image);
  if (!pgm_text.ok()) return pgm_text.status();
  Result<PgmImage> pgm = ParsePgm(pgm_text.value(), files.image);
  if (!pgm.ok()) return pgm.status();
  OccupancyGrid grid = MakeOccupancyGrid(pgm.value(), yaml.value());

  Result<std::string> graph_text = ReadFile(files.graph);
  if (!graph_text.ok()) return graph_text.status();
  Result<PatrolGraph> graph = ParsePatrolGraph(graph_text.value(), files.graph, grid.origin());
  if (!graph.ok()) return graph.status();

  return AssembleMapBundle(name, scenario.description, std::move(files), std::move(grid),
                           std::move(graph).value(), std::move(scenario.sources));
}

}  // namespace vigil
