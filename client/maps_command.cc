// `vigil maps`: every map on the search path, loaded and validated, with its
// size, patrol graph and named sources. A map that fails to load is listed
// with its error, and the exit code says so.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "client/cli_common.h"

namespace vigil::cli {
namespace {

struct MapsOptions {
  MapPathOptions path;
  std::string format = "table";
};

int RunMaps(const MapsOptions& o) {
  const MapCatalog catalog = o.path.Catalog();
  nlohmann::json out = nlohmann::json::array();
  int failures = 0;
  if (o.format == "table") {
    std::printf("%-14s %-13s %6s %6s  %s\n", "map", "size (m)", "nodes", "edges", "sources");
  }
  for (const std::string& name : catalog.ListNames()) {
    auto bundle = catalog.Load(name);
    if (!bundle.ok()) {
      ++failures;
      if (o.format == "table") {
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
    if (o.format == "table") {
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
                     {"files", {{"scenario", b.files().scenario}, {"yaml", b.files().yaml},
                                {"image", b.files().image}, {"graph", b.files().graph}}}});
    }
  }
  if (o.format == "json") std::printf("%s\n", out.dump(2).c_str());
  return failures ? kExitBadInput : kExitOk;
}

}  // namespace

void RegisterMapsCommand(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<MapsOptions>();
  CLI::App* cmd = app.add_subcommand("maps", "List, load and validate every map on the map path");
  opts->path.Add(*cmd);
  cmd->add_option("--format", opts->format, "table or json")
      ->check(CLI::IsMember({"table", "json"}));
  cmd->final_callback([opts, &exit_code] { exit_code = RunMaps(*opts); });
}

}  // namespace vigil::cli
