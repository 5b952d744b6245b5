// TelemetrySink: a window on a running trial, one frame per step.
//
// The trial fills a frame only when a sink is attached; with none it does
// no per-step work for telemetry at all (no allocation, no copying). A frame
// and the spans in it are valid only during the call: a sink that keeps them
// copies what it needs.
#pragma once

#include <span>

#include "core/occupancy_grid.h"

namespace vigil {

enum class Role { kPatroller, kSearcher };
enum class Mode { kPatrol, kSearch, kReturn };

const char* RoleName(Role r);
const char* ModeName(Mode m);

struct RobotFrame {
  int id = 0;
  Role role = Role::kPatroller;
  Mode mode = Mode::kPatrol;
  Point position;
  bool has_goal = false;
  Point goal;            // patrol: the next node; search: the last goal; return: the node
  double rssi = 0;       // this step's reading; -inf when nothing was sensed
  bool has_estimate = false;
  Point best_position;   // the best emitter estimate this robot knows
  double best_rssi = 0;  // -inf when it knows none
  bool knows_found = false;
};

struct StepFrame {
  int step = 0;
  bool signal_on = false;  // the anomaly has started and is not yet found
  bool found = false;      // someone has found it (by the end of this step)
  std::span<const RobotFrame> robots;
  std::span<const double> node_idleness;  // true idleness per node, in steps
};

class TelemetrySink {
 public:
  virtual ~TelemetrySink() = default;
  virtual void OnStep(const StepFrame& frame) = 0;
  // Asked before each step: a sink that says no gets no frame for that step
  // and the trial fills none. This is how a worker keeps a sink on a trial
  // nobody watches yet at the cost of one call per step, and starts sending
  // frames the moment someone does.
  virtual bool active() const { return true; }
};

}  // namespace vigil
