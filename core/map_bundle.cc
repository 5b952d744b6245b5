#include "core/map_bundle.h"

#include <cmath>
#include <cstdio>
#include <deque>

namespace vigil {
namespace {

std::string Fmt(Point p) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.2f, %.2f)", p.x, p.y);
  return buf;
}

std::string NodeAt(const std::string& graph_file, const PatrolNode& n) {
  return graph_file + ":" + std::to_string(n.line) + ": node " + std::to_string(n.id) +
         " at pixel (" + std::to_string(n.cell.x) + ", " + std::to_string(n.cell.y) + ")";
}

}  // namespace

const SignalSource* MapBundle::FindSource(const std::string& name) const {
  for (const SignalSource& s : sources_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

Result<SignalSource> MapBundle::MakeSource(const std::string& name, Point p,
                                           const std::string& what) const {
  const Cell c = grid_.cell_of(p);
  const std::string head = what + " " + Fmt(p) + ": ";
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !grid_.contains(c)) {
    const Point lo = grid_.origin();
    const Point hi{lo.x + grid_.width() * grid_.resolution(),
                   lo.y + grid_.height() * grid_.resolution()};
    return Status::InvalidArgument(head + "lies outside the map, which spans " + Fmt(lo) +
                                   " to " + Fmt(hi) + " m");
  }
  if (grid_.occupied(c)) return Status::InvalidArgument(head + "lies on an occupied cell");
  if (!free_space_->connected(c, graph_.nodes[0].cell)) {
    return Status::InvalidArgument(head + "cannot be reached from the patrol graph");
  }
  return SignalSource{name, p, c, ""};
}

Result<std::shared_ptr<const MapBundle>> AssembleMapBundle(std::string name,
                                                           std::string description,
                                                           MapFiles files, OccupancyGrid grid,
                                                           PatrolGraph graph,
                                                           std::vector<SourceSpec> sources,
                                                           std::string sha256) {
  const std::string gf = files.graph;  // a copy: `files` moves into the bundle
  if (graph.image_width != grid.width() || graph.image_height != grid.height()) {
    return Status::InvalidArgument(
        gf + ":1: the graph is for a " + std::to_string(graph.image_width) + " x " +
        std::to_string(graph.image_height) + " image but " + files.image + " is " +
        std::to_string(grid.width()) + " x " + std::to_string(grid.height()));
  }
  if (std::abs(graph.resolution - grid.resolution()) > 1e-9 * grid.resolution()) {
    return Status::InvalidArgument(gf + ":1: the graph's resolution " +
                                   std::to_string(graph.resolution) + " differs from " +
                                   files.yaml + "'s " + std::to_string(grid.resolution()));
  }
  auto b = std::shared_ptr<MapBundle>(new MapBundle());
  b->name_ = std::move(name);
  b->description_ = std::move(description);
  b->sha256_ = std::move(sha256);
  b->files_ = std::move(files);
  b->grid_ = std::move(grid);
  b->graph_ = std::move(graph);
  b->free_space_ = std::make_unique<FreeSpace>(b->grid_);
  b->jump_table_ = std::make_unique<JumpTable>(b->grid_);
  const PatrolGraph& g = b->graph_;
  const FreeSpace& fs = *b->free_space_;

  for (const PatrolNode& n : g.nodes) {
    if (b->grid_.occupied(n.cell)) {
      return Status::InvalidArgument(NodeAt(gf, n) + " lies on an occupied cell");
    }
  }
  for (const PatrolNode& n : g.nodes) {
    if (!fs.connected(n.cell, g.nodes[0].cell)) {
      return Status::InvalidArgument(NodeAt(gf, n) +
                                     " cannot be reached through free space from node 0");
    }
  }
  // The graph itself must be connected: a team split in two never patrols
  // the other half.
  std::vector<bool> reached(g.size(), false);
  std::deque<int> queue{0};
  reached[0] = true;
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (const PatrolEdge& e : g.nodes[v].edges) {
      if (!reached[e.to]) {
        reached[e.to] = true;
        queue.push_back(e.to);
      }
    }
  }
  for (const PatrolNode& n : g.nodes) {
    if (!reached[n.id]) {
      return Status::InvalidArgument(gf + ":" + std::to_string(n.line) +
                                     ": the patrol graph is disconnected: node " +
                                     std::to_string(n.id) + " cannot be reached from node 0 "
                                     "along edges");
    }
  }

  for (SourceSpec& spec : sources) {
    if (b->FindSource(spec.name)) {
      return Status::InvalidArgument(spec.where + ": source name '" + spec.name +
                                     "' is used twice");
    }
    Result<SignalSource> s = b->MakeSource(spec.name, spec.position,
                                           spec.where + " (source '" + spec.name + "')");
    if (!s.ok()) return s.status();
    s->note = std::move(spec.note);
    b->sources_.push_back(std::move(s).value());
  }
  return std::shared_ptr<const MapBundle>(std::move(b));
}

}  // namespace vigil
