// static: the paper's fixed roles. No team, so the trial takes its
// fixed-role path and runs exactly as it does without a role policy.
#include "core/role_policy.h"

namespace vigil {
namespace {

class Static final : public RolePolicy {
 public:
  const char* name() const override { return "static"; }
  std::unique_ptr<RoleTeam> Start(const TrialParams&) const override { return nullptr; }
};

}  // namespace

const RolePolicy& StaticRoles() {
  static const Static policy;
  return policy;
}

}  // namespace vigil
