// Bytes to bundle: the scenario, YAML, image and graph parsers applied in
// turn, each error naming the file it is about. The checks that the files
// name each other (scenario -> YAML and graph, YAML -> image) are what a
// catalog does by looking the names up on disk; a set that arrived over the
// network gets the same guarantee from them.
#include "core/map_file_set.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cctype>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>

#include "core/map_yaml.h"
#include "core/patrol_graph.h"
#include "core/pgm_image.h"

namespace vigil {
namespace {

std::string LineCol(std::string_view text, std::size_t byte) {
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

// The last component of a path as written in a YAML ("../img/a.pgm" -> "a.pgm").
std::string BaseName(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// One digest over several pieces; OpenSSL's EVP interface (the low-level
// SHA256_* calls are deprecated in OpenSSL 3).
class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new(), EVP_MD_CTX_free) { EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr); }
  void Add(std::string_view bytes) { EVP_DigestUpdate(ctx_.get(), bytes.data(), bytes.size()); }
  std::string Hex() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int n = 0;
    EVP_DigestFinal_ex(ctx_.get(), digest, &n);
    static const char* const kHex = "0123456789abcdef";
    std::string out;
    out.reserve(2 * n);
    for (unsigned int i = 0; i < n; ++i) {
      out += kHex[digest[i] >> 4];
      out += kHex[digest[i] & 15];
    }
    return out;
  }

 private:
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx_;
};

}  // namespace

bool IsValidMapName(const std::string& name) {
  if (name.empty() || name.size() > 128 || name == "." || name == "..") return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

bool IsBareFileName(const std::string& f) {
  return !f.empty() && f.find('/') == std::string::npos && f != "." && f != "..";
}

Result<MapScenario> ParseMapScenario(std::string_view text, const std::string& file) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return Status::InvalidArgument(file + ":" + LineCol(text, e.byte) + ": not valid JSON");
  } catch (const nlohmann::json::exception&) {
    // Not a syntax error but still unreadable: a number too large for a
    // double (1e400) is out_of_range.406, which must not escape (a case
    // of fuzz/map_scenario_fuzz.cc's).
    return Status::InvalidArgument(file + ": not valid JSON: a number too large");
  }
  auto err = [&](const std::string& ptr, const std::string& msg) {
    return Status::InvalidArgument(file + ": " + ptr + ": " + msg);
  };
  if (!j.is_object()) return err("/", "a scenario must be a JSON object");
  static const std::set<std::string> known = {"name", "description", "occupancy", "graph", "sources"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!known.count(it.key())) return err("/" + it.key(), "unknown key");
  }
  MapScenario s;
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

std::string Sha256Hex(std::string_view bytes) {
  Sha256 h;
  h.Add(bytes);
  return h.Hex();
}

bool IsSha256Hex(std::string_view text) {
  return text.size() == 64 &&
         std::all_of(text.begin(), text.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

std::string MapContentSha256(const MapFileSet& files) {
  Sha256 h;
  auto add = [&h](const char* role, const MapFile& f) {
    h.Add(std::string(role) + " " + std::to_string(f.bytes.size()) + "\n");
    h.Add(f.bytes);
  };
  if (files.scenario) add("scenario", *files.scenario);
  add("yaml", files.yaml);
  add("image", files.image);
  add("graph", files.graph);
  return h.Hex();
}

Result<std::shared_ptr<const MapBundle>> BuildMapBundle(const MapFileSet& files, MapFiles where) {
  if (!IsValidMapName(files.map)) {
    return Status::InvalidArgument("map name '" + files.map.substr(0, 64) +
                                   "' is not a plain name (letters, digits, '_', '-', '.')");
  }
  if (files.scenario && where.scenario.empty()) where.scenario = files.scenario->name;
  if (where.yaml.empty()) where.yaml = files.yaml.name;
  if (where.image.empty()) where.image = files.image.name;
  if (where.graph.empty()) where.graph = files.graph.name;
  if (!files.scenario) where.scenario.clear();
  for (const auto& [role, f] : {std::pair{"scenario", files.scenario ? &*files.scenario : nullptr},
                                std::pair{"yaml", &files.yaml}, std::pair{"image", &files.image},
                                std::pair{"graph", &files.graph}}) {
    if (f != nullptr && !IsBareFileName(f->name)) {
      return Status::InvalidArgument("map '" + files.map + "': the " + role + " file's name '" +
                                     f->name.substr(0, 64) + "' is not a bare file name");
    }
  }

  MapScenario scenario;
  if (files.scenario) {
    Result<MapScenario> parsed = ParseMapScenario(files.scenario->bytes, where.scenario);
    if (!parsed.ok()) return parsed.status();
    scenario = std::move(parsed).value();
    if (scenario.occupancy != files.yaml.name) {
      return Status::InvalidArgument(where.scenario + ": /occupancy: names '" + scenario.occupancy +
                                     "', but the map's YAML is '" + files.yaml.name + "'");
    }
    if (scenario.graph != files.graph.name) {
      return Status::InvalidArgument(where.scenario + ": /graph: names '" + scenario.graph +
                                     "', but the map's graph is '" + files.graph.name + "'");
    }
  }
  Result<MapYaml> yaml = ParseMapYaml(files.yaml.bytes, where.yaml);
  if (!yaml.ok()) return yaml.status();
  if (BaseName(yaml->image) != files.image.name) {
    return Status::InvalidArgument(where.yaml + ":" + std::to_string(yaml->image_line) + ": image '" + yaml->image +
                                   "' is not the map's image '" + files.image.name + "'");
  }
  Result<PgmImage> pgm = ParsePgm(files.image.bytes, where.image);
  if (!pgm.ok()) return pgm.status();
  OccupancyGrid grid = MakeOccupancyGrid(pgm.value(), yaml.value());
  Result<PatrolGraph> graph = ParsePatrolGraph(files.graph.bytes, where.graph, grid.origin());
  if (!graph.ok()) return graph.status();
  return AssembleMapBundle(files.map, scenario.description, std::move(where), std::move(grid),
                           std::move(graph).value(), std::move(scenario.sources), MapContentSha256(files));
}

}  // namespace vigil
