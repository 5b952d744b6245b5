// RolePolicy: who patrols and who searches, step by step.
//
// k, the trial's number of searchers, is the initial split. A policy may
// then move robots between the two roles on what each robot can know: its
// own readings and estimate, what it heard within communication range, and
// the idleness it believes from the visits it heard of. The trial asks the
// policy's RoleTeam about each robot in id order once a step (after
// communication, before modes are decided) while the robot does not know
// the anomaly is found and someone knows an estimate:
//
//   patroller (patrolling)   -> kToSearch: becomes a searcher, and searches
//                               from this step on (it knows an estimate)
//   searcher (searching)     -> kToPatrol: becomes a patroller and returns
//                               to the nearest node, then patrols
//   anything else            -> kKeep (a searcher still waiting for an
//                               estimate, or returning, is not asked)
//
// A patroller senses only with pm; a searcher always does. "static" has no
// team (Start returns null): the trial then runs exactly as with fixed
// roles, bit for bit, and at no cost.
//
// Registering one is a file (role_NAME.cc, defining `const RolePolicy&
// NameRoles()`) and a line in core/role_policies.def. A policy draws only
// from the Rng it is given (the trial's role stream, kRoleStream), so it
// never moves the patrol or search draws.
#pragma once

#include <memory>
#include <span>
#include <string>

#include "core/random.h"
#include "core/search_algorithm.h"
#include "core/telemetry.h"
#include "core/trial_params.h"

namespace vigil {

// What the trial can tell a policy about a robot beyond its own state,
// computed only when asked (each is a pass over the team or the graph).
class RoleSenses {
 public:
  virtual ~RoleSenses() = default;
  // The mean over nodes of the idleness robot `id` believes (steps since
  // the last visit it heard of) at this step.
  virtual double BelievedIdleness(int id) const = 0;
  // How many other robots it heard this step that are searching.
  virtual int SearchersHeard(int id) const = 0;
};

// One robot as a policy sees it.
struct RoleView {
  int id = 0;
  int t = 0;            // this step
  Role role = Role::kPatroller;
  Mode mode = Mode::kPatrol;
  Estimate known_best;  // its best estimate, own or heard (valid: it knows one)
  int improved_at = 0;  // the last step known_best got better (0: never)
  int search_since = 0; // the step it last started searching
  const RoleSenses* senses = nullptr;
  const TrialParams* params = nullptr;
};

enum class RoleChange { kKeep, kToSearch, kToPatrol };

// A policy's state for one trial.
class RoleTeam {
 public:
  virtual ~RoleTeam() = default;
  virtual RoleChange Decide(const RoleView& v, Rng& rng) = 0;
  // Whether Decide can change the role of robots with this role at all;
  // the trial asks only about those (read once, as the trial starts). A
  // policy that never sends searchers back says no for kSearcher and is
  // spared a call a robot a step.
  virtual bool Asks(Role role) const {
    (void)role;
    return true;
  }
};

class RolePolicy {
 public:
  virtual ~RolePolicy() = default;
  virtual const char* name() const = 0;
  // Null: roles never change (static).
  virtual std::unique_ptr<RoleTeam> Start(const TrialParams& p) const = 0;
  // The TrialParams fields the policy reads (none for static).
  virtual std::span<const char* const> params() const { return {}; }
};

// Null when no policy has that name.
const RolePolicy* FindRolePolicy(const std::string& name);
// "static, give-up, ..." in registry order.
std::string RolePolicyNames();

// The policy's own parameters as text, "give_up_after=300" or
// "recruit_rssi=-50;recruit_cap=4" (its params() in order, values as
// FormatTrialParam writes them; "" for static): with `roles`, what tells
// two configurations of the role policies apart.
std::string RoleConfigOf(const TrialParams& p);

// The response threshold function T_theta(s) = s^2 / (s^2 + theta^2): 0 at
// s <= 0, one half at s = theta.
double ResponseThreshold(double s, double theta);

}  // namespace vigil
