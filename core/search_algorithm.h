// SearchAlgorithm: how a searching robot proposes its next goal.
//
// An algorithm sees only what the robot knows (SearchView) and keeps its
// per-robot state in a plain SearchMemory that the trial owns; it is
// stateless itself, so one instance serves every robot of every trial. The
// trial does the rest the same way for every algorithm: it calls Propose
// every period() steps, moves a goal that lies in an obstacle to the first
// free cell beyond it, plans the path with A*, and keeps a robot still when
// the proposal says so (a repulsion-only goal).
//
// Adding an algorithm: write one file that defines the class and a function
// returning its instance, then add one line to core/search_algorithms.def.
// docs/EXTENDING.md walks through search_ecoli.cc as the example.
#pragma once

#include <limits>
#include <span>
#include <string>

#include "core/occupancy_grid.h"
#include "core/random.h"
#include "core/trial_params.h"

namespace vigil {

inline constexpr double kNoReading = -std::numeric_limits<double>::infinity();

struct Estimate {
  Point position;
  double rssi = kNoReading;
  bool valid() const { return rssi > kNoReading; }
};

struct SearchView {
  Point position;
  double reading = kNoReading;  // this step's RSSI; kNoReading below the floor
  Estimate own_best;            // the best reading the robot took itself
  Estimate known_best;          // the best it knows, own or heard (always valid here)
  std::span<const Point> neighbours;  // positions heard this step
  const TrialParams* params = nullptr;
};

// Per-robot state, reset when a robot starts searching.
struct SearchMemory {
  Point velocity;                  // PSO, metres per update
  bool has_heading = false;        // ECOLI has chosen its first heading
  double heading = 0;              // ECOLI, radians
  double last_reading = kNoReading;  // the reading at the previous update (set by the trial)
};

struct Proposal {
  Point goal;
  bool stay = false;  // stand still for this update (PSO's repulsion-only goal)
};

class SearchAlgorithm {
 public:
  virtual ~SearchAlgorithm() = default;
  virtual Proposal Propose(const SearchView& view, SearchMemory& memory, Rng& rng) const = 0;
  // Steps between two proposals.
  virtual int period(const TrialParams& p) const = 0;
};

// The registry: null for an unknown name.
const SearchAlgorithm* FindSearchAlgorithm(const std::string& name);
std::string SearchAlgorithmNames();  // "pso, ecoli, hcpso"

// The building blocks, shared by HC-PSO.
Proposal ProposePso(const SearchView& view, SearchMemory& memory, Rng& rng);
Proposal ProposeEcoli(const SearchView& view, SearchMemory& memory, Rng& rng);

}  // namespace vigil
