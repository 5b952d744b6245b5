// threshold: fixed response thresholds (see role_threshold.h).
#include "core/role_threshold.h"

#include <algorithm>
#include <vector>

namespace vigil {
namespace {

class ThresholdTeam final : public RoleTeam {
 public:
  ThresholdTeam(const TrialParams& p, bool learn)
      : learn_(learn), theta_search_(p.n, p.threshold_signal), theta_patrol_(p.n, p.threshold_idleness) {}

  RoleChange Decide(const RoleView& v, Rng& rng) override {
    const TrialParams& p = *v.params;
    if (v.t % p.role_period != 0) return RoleChange::kKeep;
    const bool searching = v.mode == Mode::kSearch;
    double& ts = theta_search_[v.id];
    double& tp = theta_patrol_[v.id];
    const double search_pull = v.known_best.valid() ? ResponseThreshold(v.known_best.rssi - p.stimulus_rssi_from, ts) : 0;
    RoleChange change = RoleChange::kKeep;
    if (searching) {
      const double patrol_pull = ResponseThreshold(v.senses->BelievedIdleness(v.id) - p.stimulus_idleness_from, tp);
      const double prob = patrol_pull * (1 - search_pull);
      if (prob > 0 && rng.Uniform() < prob) change = RoleChange::kToPatrol;
    } else if (search_pull > 0) {
      const double patrol_pull = ResponseThreshold(v.senses->BelievedIdleness(v.id) - p.stimulus_idleness_from, tp);
      const double prob = search_pull * (1 - patrol_pull);
      if (prob > 0 && rng.Uniform() < prob) change = RoleChange::kToSearch;
    }
    if (learn_) {
      const bool will_search = change == RoleChange::kToSearch || (searching && change == RoleChange::kKeep);
      const double xi = p.threshold_learning;
      double& down = will_search ? ts : tp;
      double& up = will_search ? tp : ts;
      const double down0 = will_search ? p.threshold_signal : p.threshold_idleness;
      const double up0 = will_search ? p.threshold_idleness : p.threshold_signal;
      down = std::max(down * (1 - xi), down0 / 10);
      up = std::min(up * (1 + xi), up0 * 10);
    }
    return change;
  }

 private:
  bool learn_;
  std::vector<double> theta_search_, theta_patrol_;  // per robot
};

class Threshold final : public RolePolicy {
 public:
  const char* name() const override { return "threshold"; }
  std::span<const char* const> params() const override {
    static constexpr const char* kParams[] = {"threshold_signal", "threshold_idleness", "stimulus_rssi_from", "stimulus_idleness_from", "role_period"};
    return kParams;
  }
  std::unique_ptr<RoleTeam> Start(const TrialParams& p) const override { return StartThresholdTeam(p, false); }
};

}  // namespace

std::unique_ptr<RoleTeam> StartThresholdTeam(const TrialParams& p, bool learn) {
  return std::make_unique<ThresholdTeam>(p, learn);
}

const RolePolicy& ThresholdRoles() {
  static const Threshold policy;
  return policy;
}

}  // namespace vigil
