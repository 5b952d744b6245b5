// The worker applies no limits of its own to a spec: vigild applied its
// limits when it accepted the sweep, and a plan here must be vigild's.
#include "worker/sweep_plans.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <limits>
#include <optional>

namespace vigil::worker {

namespace {

// Plans kept for sweeps a claim may lease again.
constexpr std::size_t kMaxPlans = 16;

}  // namespace

Result<std::shared_ptr<const SweepPlan>> PlanSweep(std::int64_t sweep_id, const v1::SweepPlanSource& source) {
  MapSourcesLookup lookup = [&source](const std::string& map) -> std::optional<std::vector<std::string>> {
    auto it = source.map_sources().find(map);
    if (it == source.map_sources().end()) return std::nullopt;
    return std::vector<std::string>(it->second.names().begin(), it->second.names().end());
  };
  SweepLimits limits;
  limits.max_trials = std::numeric_limits<std::uint64_t>::max();
  limits.max_spec_bytes = std::numeric_limits<std::size_t>::max();
  auto spec = ParseSweepSpec(source.spec_json(), lookup, limits);
  if (!spec.ok()) {
    return Status::InvalidArgument("sweep " + std::to_string(sweep_id) + ": its spec does not parse here: " +
                                   spec.status().message());
  }
  auto plan = std::make_shared<const SweepPlan>(std::move(spec).value());
  if (plan->size() != static_cast<std::uint64_t>(source.total())) {
    return Status::InvalidArgument("sweep " + std::to_string(sweep_id) + ": planned here as " +
                                   std::to_string(plan->size()) + " trials, by vigild as " +
                                   std::to_string(source.total()));
  }
  return plan;
}

SweepPlans::Fresh SweepPlans::Parse(const v1::ClaimTrialsResponse& resp) {
  Fresh fresh;
  for (const auto& [sweep, source] : resp.plans()) fresh.emplace(sweep, PlanSweep(sweep, source));
  return fresh;
}

SweepPlans::Decoded SweepPlans::Decode(const v1::ClaimTrialsResponse& resp, const Fresh& fresh) {
  for (const auto& [sweep, plan] : fresh) {
    if (plan.ok()) plans_[sweep] = plan.value();
  }
  Decoded out;
  for (const v1::TrialRange& r : resp.ranges()) {
    std::shared_ptr<const SweepPlan> plan;
    std::string error;
    if (auto f = fresh.find(r.sweep_id()); f != fresh.end() && !f->second.ok()) {
      error = f->second.status().message();
    } else if (auto known = plans_.find(r.sweep_id()); known == plans_.end()) {
      error = "sweep " + std::to_string(r.sweep_id()) + ": vigild sent no plan";
    } else if (r.first() < 0 || r.count() < 1 ||
               static_cast<std::uint64_t>(r.first()) + static_cast<std::uint64_t>(r.count()) > known->second->size()) {
      error = "sweep " + std::to_string(r.sweep_id()) + ": trials " + std::to_string(r.first()) + " + " +
              std::to_string(r.count()) + " are not all in its plan of " + std::to_string(known->second->size());
    } else if (known->second->Trial(static_cast<std::uint64_t>(r.first())).params.seed != r.first_seed()) {
      error = "sweep " + std::to_string(r.sweep_id()) + ": trial " + std::to_string(r.first()) +
              " has another seed here than on vigild";
    } else {
      plan = known->second;
    }
    if (!plan) {
      out.why = error + "; this worker's plan of the sweep disagrees with vigild's (a vigil of another version)";
      spdlog::warn("{}; giving its trials back", out.why);
      for (std::int64_t i = 0; i < std::max(0, r.count()) && i < 10000; ++i) {
        out.unplannable.push_back({r.sweep_id(), r.first() + i, r.attempt()});
      }
      continue;
    }
    for (std::int64_t i = r.first(); i < r.first() + r.count(); ++i) {
      out.trials.push_back(QueuedTrial{r.sweep_id(), i, r.attempt(), r.send_telemetry(), plan});
    }
  }
  while (plans_.size() > kMaxPlans) plans_.erase(plans_.begin());
  return out;
}

std::vector<std::int64_t> SweepPlans::planned() const {
  std::vector<std::int64_t> out;
  for (const auto& [sweep, plan] : plans_) out.push_back(sweep);
  return out;
}

}  // namespace vigil::worker
