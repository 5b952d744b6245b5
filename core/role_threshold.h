// The response-threshold team behind "threshold" and "threshold-learn".
//
// Two tasks, two stimuli a robot can observe (Bonabeau, Theraulaz and
// Deneubourg 1996, with one threshold per task):
//
//   search stimulus  s_s = its known estimate's RSSI - stimulus_rssi_from (dB)
//   patrol stimulus  s_p = its believed mean idleness - stimulus_idleness_from (steps)
//
// Every role_period steps, a patrolling patroller takes up search with
// probability T(s_s, theta_s) (1 - T(s_p, theta_p)), and a searching
// searcher takes up patrol with probability T(s_p, theta_p) (1 - T(s_s,
// theta_s)): a robot leaves its task for the other when the other's
// stimulus is high against its threshold and its own task's is not. A
// stimulus at or below zero gives probability zero, and no draw is made.
//
// With learning (Theraulaz, Bonabeau and Deneubourg 1998), each decision
// lowers the threshold of the task the robot then does by the fraction
// threshold_learning and raises the other's by it, within a tenth and ten
// times their starting values: robots specialise.
#pragma once

#include <memory>

#include "core/role_policy.h"

namespace vigil {

std::unique_ptr<RoleTeam> StartThresholdTeam(const TrialParams& p, bool learn);

}  // namespace vigil
