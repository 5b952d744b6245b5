// Plans are kept rather than rebuilt per claim because parsing a spec (up
// to a megabyte) and checking its maps costs far more than a claim; a plan
// never changes, since a sweep's spec is never edited once stored.
#include "server/sweep_plans.h"

namespace vigil::server {

Result<std::shared_ptr<const SweepPlan>> SweepPlanCache::Get(std::int64_t sweep_id) {
  {
    std::lock_guard lock(mu_);
    if (auto it = plans_.find(sweep_id); it != plans_.end()) return it->second;
  }
  auto info = store_.GetSweep(sweep_id, SweepView::kWithSpec);
  if (!info.ok()) return info.status();
  auto spec = validate_(info->spec_json);
  if (!spec.ok()) return Status::InvalidArgument("sweep " + std::to_string(sweep_id) + ": stored spec no longer valid: " + spec.status().message());
  auto plan = std::make_shared<const SweepPlan>(std::move(spec).value());
  std::lock_guard lock(mu_);
  plans_.emplace(sweep_id, plan);
  return plan;
}

}  // namespace vigil::server
