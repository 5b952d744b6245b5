// TrialWorld: the read-only part of a trial that depends only on the map,
// the source and the physics — the signal map, the A* path of every patrol
// edge, and which cells count as visiting which node.
//
// Building it costs milliseconds (a signal map, one A* per edge); running a
// trial on it costs about as much. So a process builds each world once and
// every trial of that (map, source, physics) shares it across threads.
#pragma once

#include <memory>
#include <vector>

#include "core/map_bundle.h"
#include "core/signal_map.h"
#include "core/status.h"
#include "core/trial_params.h"

namespace vigil {

class TrialWorld {
 public:
  // `cache` may be null. Uses params' signal model and visit_radius only.
  static Result<std::shared_ptr<const TrialWorld>> Make(std::shared_ptr<const MapBundle> bundle,
                                                        const SignalSource& source,
                                                        const TrialParams& params,
                                                        SignalMapCache* cache = nullptr);

  const MapBundle& bundle() const { return *bundle_; }
  const SignalMap& signal() const { return *signal_; }
  const SignalSource& source() const { return source_; }
  const SignalParams& signal_params() const { return signal_params_; }
  double visit_radius() const { return visit_radius_; }

  // The cell centres from node `from` (exclusive) to node `to` (inclusive)
  // along a shortest path; `edge` indexes graph().nodes[from].edges.
  const std::vector<Point>& route(int from, int edge) const { return routes_[from][edge]; }

  // The node whose visit radius holds cell c's centre; -1 for none, -2 when
  // several do (then check each node: see VisitedNodes).
  int visit_node(Cell c) const { return visit_[bundle_->grid().index(c)]; }

 private:
  TrialWorld() = default;
  std::shared_ptr<const MapBundle> bundle_;
  std::shared_ptr<const SignalMap> signal_;
  SignalSource source_;
  SignalParams signal_params_;
  double visit_radius_ = 0;
  std::vector<std::vector<std::vector<Point>>> routes_;
  std::vector<int> visit_;
};

}  // namespace vigil
