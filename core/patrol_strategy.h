// PatrolStrategy: which neighbour a patrolling robot heads for next.
//
// Called when a robot arrives at a node. The strategy sees the robot's own
// beliefs (idleness of every node as far as it has heard, and how many other
// robots it believes are heading for each node) and returns a neighbour of
// `at`. Like SearchAlgorithm it is stateless: the trial owns the beliefs.
// The beliefs are indexed by node id but filled only at `at`'s neighbours
// (and `at`), the nodes a choice can be about: a strategy reads no other
// entry.
// Registering one is a line in core/patrol_strategies.def.
#pragma once

#include <span>
#include <string>

#include "core/patrol_graph.h"
#include "core/random.h"
#include "core/trial_params.h"

namespace vigil {

struct PatrolView {
  const PatrolGraph* graph = nullptr;
  int at = 0;                          // the node just reached
  std::span<const double> idleness;    // believed idleness per node, in steps (at's neighbours only)
  std::span<const int> intended;       // other robots believed heading there (at's neighbours only)
  int team_size = 1;                   // R in SEBS
  const TrialParams* params = nullptr;
};

class PatrolStrategy {
 public:
  virtual ~PatrolStrategy() = default;
  virtual int ChooseNext(const PatrolView& view, Rng& rng) const = 0;
};

const PatrolStrategy* FindPatrolStrategy(const std::string& name);
std::string PatrolStrategyNames();

// SEBS's probability for one neighbour (exposed for tests): gain-based
// p(gain), then the intention penalty for c > 0 other robots heading there.
double SebsProbability(double gain, int others_intending, int team_size, const TrialParams& p);

}  // namespace vigil
