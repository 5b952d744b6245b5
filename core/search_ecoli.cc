// ECOLI: E. coli chemotaxis (after Holland & Melhuish 1996), as the paper
// uses it. At each update the robot compares this reading with the one at
// the previous update: if it is worse it reverses (180 degrees), otherwise
// it carries on; then with probability 0.25 it turns +45 degrees and with
// probability 0.25 -45 degrees. The goal is ecoli_step metres ahead.
//
// The first heading points at the best estimate the robot knows (the reason
// it started searching); when it stands on it, along the robot's PSO
// velocity (HC-PSO hands over a moving robot), else uniformly at random.
// ecoli_first_heading = random makes it uniformly random always (the
// sensitivity study's alternative reading).
#include <cmath>
#include <numbers>

#include "core/search_algorithm.h"

namespace vigil {

Proposal ProposeEcoli(const SearchView& view, SearchMemory& memory, Rng& rng) {
  const TrialParams& p = *view.params;
  const Point x = view.position;
  constexpr double kPi = std::numbers::pi;
  if (!memory.has_heading) {
    memory.has_heading = true;
    const double dx = view.known_best.position.x - x.x, dy = view.known_best.position.y - x.y;
    const Point v = memory.velocity;
    if (p.ecoli_first_heading == "random") {
      memory.heading = 2 * kPi * rng.Uniform();
    } else if (std::hypot(dx, dy) > 1e-9) {
      memory.heading = std::atan2(dy, dx);
    } else if (std::hypot(v.x, v.y) > 1e-9) {
      memory.heading = std::atan2(v.y, v.x);
    } else {
      memory.heading = 2 * kPi * rng.Uniform();
    }
  } else if (view.reading < memory.last_reading) {
    memory.heading += kPi;
  }
  const double u = rng.Uniform();
  if (u < 0.25) {
    memory.heading += kPi / 4;
  } else if (u < 0.5) {
    memory.heading -= kPi / 4;
  }
  memory.heading = std::remainder(memory.heading, 2 * kPi);  // keep it in [-pi, pi]
  return {{x.x + p.ecoli_step * std::cos(memory.heading),
           x.y + p.ecoli_step * std::sin(memory.heading)},
          false};
}

namespace {

class Ecoli final : public SearchAlgorithm {
 public:
  Proposal Propose(const SearchView& view, SearchMemory& memory, Rng& rng) const override {
    return ProposeEcoli(view, memory, rng);
  }
  int period(const TrialParams& p) const override { return p.ecoli_period; }
};

}  // namespace

const SearchAlgorithm& EcoliSearch() {
  static const Ecoli instance;
  return instance;
}

}  // namespace vigil
