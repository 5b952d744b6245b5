// recruit: a patroller that knows a strong signal joins the search.
//
// A patrolling robot whose known estimate (its own reading, with pm, or one
// heard from a searcher) reaches recruit_rssi becomes a searcher, while it
// hears fewer than recruit_cap searching robots: the cap keeps a cluster of
// searchers from pulling in every patroller that passes. A recruit searches
// until the anomaly is found, as a searcher of the initial split does.
// Searchers never give up.
#include "core/role_policy.h"

namespace vigil {
namespace {

class RecruitTeam final : public RoleTeam {
 public:
  RoleChange Decide(const RoleView& v, Rng&) override {
    if (v.role != Role::kPatroller || !(v.known_best.rssi >= v.params->recruit_rssi)) return RoleChange::kKeep;
    // (A cap of 0 recruits nobody: no need to count.)
    if (v.params->recruit_cap <= 0 || v.senses->SearchersHeard(v.id) >= v.params->recruit_cap) return RoleChange::kKeep;
    return RoleChange::kToSearch;
  }
  bool Asks(Role role) const override { return role == Role::kPatroller; }
};

class Recruit final : public RolePolicy {
 public:
  std::span<const char* const> params() const override {
    static constexpr const char* kParams[] = {"recruit_rssi", "recruit_cap"};
    return kParams;
  }
  const char* name() const override { return "recruit"; }
  std::unique_ptr<RoleTeam> Start(const TrialParams&) const override { return std::make_unique<RecruitTeam>(); }
};

}  // namespace

const RolePolicy& RecruitRoles() {
  static const Recruit policy;
  return policy;
}

}  // namespace vigil
