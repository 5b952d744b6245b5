// PSO: Charged PSO (Blackwell & Bentley 2002) as the paper uses it.
//
//   v <- w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)        r1, r2 ~ U[0,1) per axis
//   rep = sum over heard robots j within R of  s (1 - d/R) (x - x_j) / d
//
// The repulsion keeps searchers apart and moving until a robot has itself
// sensed a strong signal (repulsion_cutoff). When the swarm exerts no pull
// on the robot (|v| < pso_min_attraction: it stands on its own and the
// swarm's best point, with no momentum) and repulsion alone would move it,
// the goal "comes from repulsion" and the robot stands still for the update
// (paper, section 2.5) instead of being pushed off the best point.
// Otherwise the goal is x + v + rep with the step clamped to max_velocity.
// A robot that has no reading of its own uses its position as pbest (no
// cognitive pull).
#include <cmath>

#include "core/search_algorithm.h"

namespace vigil {

Proposal ProposePso(const SearchView& view, SearchMemory& memory, Rng& rng) {
  const TrialParams& p = *view.params;
  const Point x = view.position;
  const Point pbest = view.own_best.valid() ? view.own_best.position : x;
  const Point gbest = view.known_best.position;
  const double r1x = rng.Uniform(), r1y = rng.Uniform();
  const double r2x = rng.Uniform(), r2y = rng.Uniform();
  Point v{p.inertia * memory.velocity.x + p.c1 * r1x * (pbest.x - x.x) + p.c2 * r2x * (gbest.x - x.x),
          p.inertia * memory.velocity.y + p.c1 * r1y * (pbest.y - x.y) + p.c2 * r2y * (gbest.y - x.y)};

  Point rep{0, 0};
  if (!(view.own_best.rssi >= p.repulsion_cutoff)) {
    for (const Point& o : view.neighbours) {
      const double dx = x.x - o.x, dy = x.y - o.y;
      const double d = std::sqrt(dx * dx + dy * dy);
      if (d <= 1e-9 || d >= p.repulsion_radius) continue;
      const double m = p.repulsion_strength * (1.0 - d / p.repulsion_radius);
      rep.x += m * dx / d;
      rep.y += m * dy / d;
    }
  }
  // stand_still: "alone" (default) as above; "outweighs" reads "the goal is
  // the result of repulsion" as "repulsion is the stronger term"; "never"
  // lets repulsion always add.
  const bool repelled = rep.x != 0 || rep.y != 0;
  const double pull = std::hypot(v.x, v.y);
  const bool stand = p.stand_still == "alone"       ? pull < p.pso_min_attraction && repelled
                     : p.stand_still == "outweighs" ? repelled && std::hypot(rep.x, rep.y) > pull
                                                    : false;
  if (stand) {
    memory.velocity = {0, 0};
    return {x, true};
  }
  v.x += rep.x;
  v.y += rep.y;
  const double speed = std::hypot(v.x, v.y);
  if (speed > p.max_velocity) {
    v.x *= p.max_velocity / speed;
    v.y *= p.max_velocity / speed;
  }
  memory.velocity = v;
  return {{x.x + v.x, x.y + v.y}, false};
}

namespace {

class Pso final : public SearchAlgorithm {
 public:
  Proposal Propose(const SearchView& view, SearchMemory& memory, Rng& rng) const override {
    return ProposePso(view, memory, rng);
  }
  int period(const TrialParams& p) const override { return p.pso_period; }
};

}  // namespace

const SearchAlgorithm& PsoSearch() {
  static const Pso instance;
  return instance;
}

}  // namespace vigil
