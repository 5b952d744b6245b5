// RunTrial: one simulated trial, from its parameters to its outcome.
//
// A team of n robots, k of them searchers, patrols the map's graph; at a
// random step in [onset_min, onset_max] the emitter switches on; searchers
// hunt it with the chosen algorithm until someone measures found_threshold,
// then go back to patrolling. Each 1 s step runs these phases in order:
//
//   sense -> communicate -> decide modes -> move (patrol / search / return)
//         -> count node visits -> accumulate idleness -> telemetry (if any)
//
// Communication exchanges the state each robot had at the start of the
// phase, so information crosses one hop per step (relaying takes steps).
// The trial is a pure function of (world, params): same input, same result
// and telemetry bit for bit, on any run, thread or process.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/telemetry.h"
#include "core/trial_control.h"
#include "core/trial_params.h"
#include "core/trial_world.h"

namespace vigil {

struct TrialResult {
  double idleness = 0;      // mean over nodes of true idleness, averaged over idleness_from..steps
  double max_idleness = 0;  // the largest node idleness in that window, in steps
  std::vector<double> node_idleness;  // per node, averaged over the window
  int onset = 0;            // the step the emitter switched on
  bool found = false;
  int found_step = -1;      // -1 when not found
  int ttf = 0;              // found_step - onset; steps - onset when not found (censored)
  std::string found_by;     // "searcher", "patroller" or "" (not found)
  int search_steps = 0;     // robot-steps spent in search mode
  std::vector<int> searchers;  // robot ids of the k searchers (the initial split)

  // patrolling_sim's metrics (docs/MODEL.md, "Patrol metrics"), over the
  // same window. A node's idleness at a visit is the steps since the last
  // step a robot was at it (visits on consecutive steps are one visit; a
  // node's first visit has none); nodes with no such visit in the window
  // are left out of the three node statistics.
  double visit_idleness = 0;        // mean over nodes of each node's mean idleness at its visits
  double visit_idleness_worst = 0;  // the largest node's mean idleness at its visits
  double visit_idleness_sd = 0;     // population standard deviation of those node means
  double visit_idleness_max = 0;    // the largest idleness at any one visit
  // Robot-steps in which a robot has a lower-id robot within
  // interference_distance (patrolling_sim's check, every step); -1 when
  // interference_distance is 0 (not measured).
  std::int64_t interference = -1;

  // Roles over the trial (all zero under roles = static but
  // robot_search_steps): role changes made by the role policy, in all and
  // per robot, and robot-steps each robot spent in search mode (summing to
  // search_steps).
  int role_switches = 0;
  std::vector<int> robot_role_switches;
  std::vector<int> robot_search_steps;
};

// Fails (InvalidArgument naming the field) when params are invalid or do not
// fit the world (its signal model or visit radius differ), and with
// Cancelled when `control` (optional) asks it to stop; `control->steps_done`
// follows the trial step by step (trial_control.h).
Result<TrialResult> RunTrial(const TrialWorld& world, const TrialParams& params,
                             TelemetrySink* sink = nullptr, TrialControl* control = nullptr);

// The seed streams a trial splits its seed into (docs/MODEL.md).
enum SeedStream : std::uint64_t { kSetupStream = 1, kPatrolStream = 2, kSearchStream = 3, kRoleStream = 4 };

}  // namespace vigil
