// threshold-learn: response thresholds that adapt to the work a robot
// does (see role_threshold.h). Chosen as the literature's stronger
// variant: fixed thresholds let every robot that hears a weak estimate
// flip back and forth; learned ones make the robots that found signal the
// team's searchers and keep the others patrolling (Theraulaz et al. 1998).
#include "core/role_threshold.h"

namespace vigil {
namespace {

class ThresholdLearn final : public RolePolicy {
 public:
  const char* name() const override { return "threshold-learn"; }
  std::span<const char* const> params() const override {
    static constexpr const char* kParams[] = {"threshold_signal", "threshold_idleness", "stimulus_rssi_from", "stimulus_idleness_from", "role_period", "threshold_learning"};
    return kParams;
  }
  std::unique_ptr<RoleTeam> Start(const TrialParams& p) const override { return StartThresholdTeam(p, true); }
};

}  // namespace

const RolePolicy& ThresholdLearnRoles() {
  static const ThresholdLearn policy;
  return policy;
}

}  // namespace vigil
