// `vigil signal`: compute one source's signal map and write it as a picture
// and/or as raw CSV, with a summary on stdout. It is how anyone checks the
// propagation model against their own arithmetic.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "client/cli_common.h"
#include "client/heatmap_image.h"
#include "core/printable.h"
#include "core/signal_map.h"

namespace vigil::cli {
namespace {

struct SignalOptions {
  MapPathOptions path;
  std::string map;
  std::string source;
  std::string out;
  std::string csv;
  SignalParams params;
  HeatmapScale scale;
};

int RunSignal(const SignalOptions& o) {
  if (o.out.empty() && o.csv.empty()) {
    return Fail(Status::InvalidArgument("nothing to write: give --out FILE.png|FILE.pgm and/or --csv FILE"));
  }
  auto bundle = o.path.Catalog().Load(o.map);
  if (!bundle.ok()) return Fail(bundle.status());
  const MapBundle& b = *bundle.value();
  auto source = ResolveSource(b, o.source);
  if (!source.ok()) return Fail(source.status());

  const auto t0 = std::chrono::steady_clock::now();
  auto map = SignalMap::Compute(b.grid(), b.grid().cell_center(source->cell), o.params);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!map.ok()) return Fail(map.status().WithPrefix("--source: "));

  const OccupancyGrid& g = b.grid();
  const Point c = g.cell_center(source->cell);
  if (!o.out.empty()) {
    if (Status s = WriteHeatmap(map.value(), g, o.scale, o.out); !s.ok()) return Fail(s);
  }
  if (!o.csv.empty()) {
    char head[1024];
    std::snprintf(head, sizeof head,
                  "# vigil signal map: map=%s source=%s source_cell=%d,%d source_xy_m=%.4f,%.4f\n"
                  "# width=%d height=%d resolution_m=%.6g origin_m=%.6g,%.6g\n"
                  "# rows: top grid row (y=%d) first; columns: x=0..%d; cell (x,y) centre = "
                  "origin + (x+0.5, y+0.5)*resolution\n"
                  "# values: RSSI in dBm; empty = occupied cell\n"
                  "# model: tx_power_dbm=%.6g frequency_hz=%.6g wall_loss_db=%.6g "
                  "min_distance_cells=%.6g\n",
                  b.name().c_str(), source->name.c_str(), source->cell.x, source->cell.y, c.x, c.y,
                  g.width(), g.height(), g.resolution(), g.origin().x, g.origin().y,
                  g.height() - 1, g.width() - 1, o.params.tx_power_dbm, o.params.frequency_hz,
                  o.params.wall_loss_db, o.params.min_distance_cells);
    if (Status s = WriteSignalCsv(map.value(), g, head, o.csv); !s.ok()) return Fail(s);
  }

  int free = 0, sensed = 0, found = 0;
  for (float v : map->values()) {
    if (std::isnan(v)) continue;
    ++free;
    sensed += v >= o.scale.lo_dbm;
    found += v >= o.scale.hi_dbm;
  }
  std::printf("map        %s (%d x %d cells, %.3g m/cell, %d free)\n", TerminalSafe(b.name()).c_str(), g.width(),
              g.height(), g.resolution(), free);
  std::printf("source     %s at (%.2f, %.2f) m, cell (%d, %d)\n", TerminalSafe(source->name).c_str(), c.x, c.y,
              source->cell.x, source->cell.y);
  std::printf("rssi       max %.2f dBm, min %.2f dBm\n", map->max_dbm(), map->min_dbm());
  std::printf("coverage   %.1f%% of free cells >= %.0f dBm, %d cells >= %.0f dBm\n",
              100.0 * sensed / std::max(free, 1), o.scale.lo_dbm, found, o.scale.hi_dbm);
  std::printf("computed   in %.1f ms\n", ms);
  if (!o.out.empty()) std::printf("wrote      %s\n", TerminalSafe(o.out).c_str());
  if (!o.csv.empty()) std::printf("wrote      %s\n", TerminalSafe(o.csv).c_str());
  return kExitOk;
}

}  // namespace

void RegisterSignalCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<SignalOptions>();
  CLI::App* cmd = app.add_subcommand("signal", "Compute a source's signal map; write a heat map and/or CSV");
  o->path.Add(*cmd);
  cmd->add_option("--map", o->map, "Map name (file stem on the map path)")->required();
  cmd->add_option("--source", o->source, "Source name, or X,Y in metres (default: the map's first source)");
  cmd->add_option("--out", o->out, "Heat-map image to write (.png or .pgm)");
  cmd->add_option("--csv", o->csv, "Raw dBm values to write as CSV");
  cmd->add_option("--tx-power", o->params.tx_power_dbm, "Transmitter power, dBm")->capture_default_str();
  cmd->add_option("--frequency", o->params.frequency_hz, "Frequency, Hz")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--wall-loss", o->params.wall_loss_db, "Loss per occupied cell crossed, dB")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--min-dbm", o->scale.lo_dbm, "Heat-map scale bottom (and 'sensed' level), dBm")
      ->capture_default_str();
  cmd->add_option("--max-dbm", o->scale.hi_dbm, "Heat-map scale top (and 'found' level), dBm")
      ->capture_default_str();
  cmd->final_callback([o, &exit_code] { exit_code = RunSignal(*o); });
}

}  // namespace vigil::cli
