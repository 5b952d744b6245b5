// give-up: a searcher that stops making progress patrols again.
//
// A searching robot whose known estimate has not improved for
// give_up_after steps (counted from when it started searching, if later)
// goes back to patrol. It keeps what it knows, and searches again once it
// knows an estimate strictly better than the one it gave up on: it sensed
// (with pm) or heard something new. Patrollers of the initial split never
// search. This targets the All Search failure: searchers that stand still
// at their own best readings while nobody patrols.
#include <limits>
#include <vector>

#include "core/role_policy.h"

namespace vigil {
namespace {

class GiveUpTeam final : public RoleTeam {
 public:
  explicit GiveUpTeam(int n) : gave_up_at_(n, std::numeric_limits<double>::infinity()) {}

  RoleChange Decide(const RoleView& v, Rng&) override {
    double& gave_up = gave_up_at_[v.id];
    if (v.mode == Mode::kSearch) {
      const int since = v.improved_at > v.search_since ? v.improved_at : v.search_since;
      if (v.t - since < v.params->give_up_after) return RoleChange::kKeep;
      gave_up = v.known_best.rssi;
      return RoleChange::kToPatrol;
    }
    // A patroller: one that gave up searches again on a better estimate.
    return v.known_best.rssi > gave_up ? RoleChange::kToSearch : RoleChange::kKeep;
  }

 private:
  // Per robot: the RSSI of the estimate it gave up on; +infinity until it
  // gives up (so a patroller of the initial split never searches).
  std::vector<double> gave_up_at_;
};

class GiveUp final : public RolePolicy {
 public:
  std::span<const char* const> params() const override {
    static constexpr const char* kParams[] = {"give_up_after"};
    return kParams;
  }
  const char* name() const override { return "give-up"; }
  std::unique_ptr<RoleTeam> Start(const TrialParams& p) const override { return std::make_unique<GiveUpTeam>(p.n); }
};

}  // namespace

const RolePolicy& GiveUpRoles() {
  static const GiveUp policy;
  return policy;
}

}  // namespace vigil
