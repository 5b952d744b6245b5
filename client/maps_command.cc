// `vigil maps --local`: every map on this machine's search path, loaded and
// validated, with its size, patrol graph and named sources. A map that
// fails to load is listed with its error, and the exit code says so. (Plain
// `vigil maps` asks vigild: remote_commands.cc.)
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "client/cli_common.h"

namespace vigil::cli {

int RunLocalMaps(const MapPathOptions& path, const std::string& format) {
  const MapCatalog catalog = path.Catalog();
  nlohmann::json out = nlohmann::json::array();
  int failures = 0;
  if (format == "table") {
    std::printf("%-14s %-13s %6s %6s  %s\n", "map", "size (m)", "nodes", "edges", "sources");
  }
  for (const std::string& name : catalog.ListNames()) {
    auto bundle = catalog.Load(name);
    if (!bundle.ok()) {
      ++failures;
      if (format == "table") {
        std::printf("%-14s invalid: %s\n", name.c_str(), bundle.status().message().c_str());
      } else {
        out.push_back({{"name", name}, {"error", bundle.status().message()}});
      }
      continue;
    }
    const MapBundle& b = *bundle.value();
    const OccupancyGrid& g = b.grid();
    int edges = 0;
    for (const PatrolNode& n : b.graph().nodes) edges += static_cast<int>(n.edges.size());
    edges /= 2;
    if (format == "table") {
      std::string sources;
      for (const SignalSource& s : b.sources()) sources += (sources.empty() ? "" : ", ") + s.name;
      char size[32];
      std::snprintf(size, sizeof size, "%.1f x %.1f", g.width() * g.resolution(),
                    g.height() * g.resolution());
      std::printf("%-14s %-13s %6d %6d  %s\n", name.c_str(), size, b.graph().size(), edges,
                  sources.empty() ? "(none; use --source X,Y)" : sources.c_str());
    } else {
      nlohmann::json sources = nlohmann::json::array();
      for (const SignalSource& s : b.sources()) {
        sources.push_back({{"name", s.name}, {"x", s.position.x}, {"y", s.position.y}, {"note", s.note}});
      }
      out.push_back({{"name", name},
                     {"description", b.description()},
                     {"width_cells", g.width()},
                     {"height_cells", g.height()},
                     {"resolution", g.resolution()},
                     {"nodes", b.graph().size()},
                     {"edges", edges},
                     {"sources", sources},
                     {"sha256", b.sha256()},
                     {"files", {{"scenario", b.files().scenario}, {"yaml", b.files().yaml},
                                {"image", b.files().image}, {"graph", b.files().graph}}}});
    }
  }
  if (format == "json") std::printf("%s\n", out.dump(2).c_str());
  return failures ? kExitBadInput : kExitOk;
}

}  // namespace vigil::cli
