// The role-policy registry, generated from role_policies.def so that
// registering a policy is one line there.
#include "core/registry.h"
#include "core/role_policy.h"

namespace vigil {

#define VIGIL_ROLE_POLICY(name, fn) const RolePolicy& fn();
#include "core/role_policies.def"
#undef VIGIL_ROLE_POLICY

namespace {

constexpr RegistryEntry<RolePolicy> kPolicies[] = {
#define VIGIL_ROLE_POLICY(name, fn) {name, &fn},
#include "core/role_policies.def"
#undef VIGIL_ROLE_POLICY
};

}  // namespace

const RolePolicy* FindRolePolicy(const std::string& name) { return FindRegistered<RolePolicy>(kPolicies, name); }

std::string RolePolicyNames() { return RegisteredNames<RolePolicy>(kPolicies); }

std::string RoleConfigOf(const TrialParams& p) {
  const RolePolicy* policy = FindRolePolicy(p.roles);
  std::string out;
  if (!policy) return out;
  for (const char* name : policy->params()) {
    if (!out.empty()) out += ';';
    out += name;
    out += '=';
    out += FormatTrialParam(p, name);
  }
  return out;
}

double ResponseThreshold(double s, double theta) {
  if (!(s > 0)) return 0;
  const double s2 = s * s;
  return s2 / (s2 + theta * theta);
}

}  // namespace vigil
