// HC-PSO: the hybrid of the paper. A robot that itself holds the best
// reading it knows of searches by E. coli chemotaxis (it has no better point
// to be pulled towards, and PSO would stall it there); every other robot
// follows PSO towards that best point. Both share the robot's memory, so a
// robot can change between them from one update to the next.
#include "core/search_algorithm.h"

namespace vigil {
namespace {

class HcPso final : public SearchAlgorithm {
 public:
  Proposal Propose(const SearchView& view, SearchMemory& memory, Rng& rng) const override {
    const bool holds_best = view.own_best.valid() && view.own_best.rssi >= view.known_best.rssi;
    if (holds_best) return ProposeEcoli(view, memory, rng);
    return ProposePso(view, memory, rng);
  }
  int period(const TrialParams& p) const override { return p.pso_period; }
};

}  // namespace

const SearchAlgorithm& HcPsoSearch() {
  static const HcPso instance;
  return instance;
}

}  // namespace vigil
