// SweepPlanCache: each sweep's expansion plan (SweepPlan: trial index ->
// parameters and seed), parsed once from the sweep's stored spec and kept
// until vigild stops. A plan is rebuilt from the stored spec after a
// restart and validated against the maps and limits vigild has now; a
// spec no longer valid is an InvalidArgument saying so (the claims of that
// sweep's trials fail with it). Thread-safe.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "core/status.h"
#include "core/sweep_spec.h"
#include "db/experiment_store.h"

namespace vigil::server {

class SweepPlanCache {
 public:
  // Parses and validates a stored spec (ServerState::ValidateSpec).
  using Validator = std::function<Result<SweepSpec>(const std::string& spec_json)>;

  // `store` must outlive the cache.
  SweepPlanCache(ExperimentStore& store, Validator validate) : store_(store), validate_(std::move(validate)) {}

  // The sweep's plan; a failure (unknown sweep, invalid spec) is not kept.
  Result<std::shared_ptr<const SweepPlan>> Get(std::int64_t sweep_id);

 private:
  ExperimentStore& store_;
  const Validator validate_;
  std::mutex mu_;
  std::map<std::int64_t, std::shared_ptr<const SweepPlan>> plans_;
};

}  // namespace vigil::server
