// PatrolGraph: the nodes a team must keep visiting and the edges between them,
// read from patrolling_sim's `.graph` format.
//
// File layout (whitespace-separated; the line breaks are conventional):
//
//   <vertex count> <image width px> <image height px> <resolution> <offset x> <offset y>
//   then per vertex:  <id> <x px> <y px> <neighbour count>
//                     and per neighbour: <id> <direction word> <cost px>
//
// Pixel y counts from the image's bottom row, as the grid's y does, so pixel
// (x, y) is grid cell (x, y). A node's position is that cell's centre (plus
// the file's offset); an edge's cost is kept in pixels, as SEBS uses it, and
// in metres. Edges must be listed at both ends with the same cost: vigil's
// patrol graph is undirected.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/occupancy_grid.h"
#include "core/status.h"

namespace vigil {

struct PatrolEdge {
  int to = 0;         // node index
  int cost_px = 0;    // as in the file
  double cost_m = 0;  // cost_px * resolution
  std::string direction;
};

struct PatrolNode {
  int id = 0;    // equals the node's index in PatrolGraph::nodes
  Cell cell;     // pixel position, y from the bottom
  Point position;
  int line = 0;  // where the node starts in its file, for error messages
  std::vector<PatrolEdge> edges;
};

struct PatrolGraph {
  int image_width = 0;
  int image_height = 0;
  double resolution = 0;
  Point offset;
  std::vector<PatrolNode> nodes;
  // Harmless oddities found while parsing (a repeated edge), one line each.
  std::vector<std::string> warnings;

  int size() const { return static_cast<int>(nodes.size()); }
  // Cost in pixels of edge a-b, or -1 when a and b are not adjacent.
  int edge_cost_px(int a, int b) const;
};

// Parses the file's text and checks what the text alone can show: numbers
// where numbers belong, ids 0..count-1 each once, known direction words,
// neighbours that exist, symmetric edges (an edge repeated at the same cost
// is merged and noted in `warnings`). Positions are computed against
// `origin` (the map YAML's). Errors name `source`, the line and the node.
Result<PatrolGraph> ParsePatrolGraph(std::string_view text, const std::string& source,
                                     Point origin = {});

}  // namespace vigil
