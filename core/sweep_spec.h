// SweepSpec: an experiment described once — a grid over trial parameters,
// per-map team sizes and sources, repeats and a base seed — and its
// deterministic expansion into trials.
//
// Expansion order (the trial index) is fixed: maps in spec order, then n in
// spec order, then sources, then k, then the other grid axes in name order,
// then the repeat. The count is known before anything runs, and Trial(i)
// decodes any index directly (mixed radix), so a server can hand out
// trials by index without materialising 10^5 parameter sets.
//
// Variants make a sweep a union of grids instead of one product: each
// variant adds axes of its own (and may give its own k) to the grid's, and
// the sweep is every variant's product, one after the other within each
// (map, n, source): the static splits beside each adaptive policy over its
// own parameters, without crossing a policy's parameters with the others'
// trials. A spec without variants is one grid, numbered as above; with
// them, the variant comes after the source and before k, and Trial(i)
// finds it by prefix sums.
//
// A trial's seed is DeriveSeed(base_seed, FNV-1a of every parameter but the
// seed, as text, and the repeat): the same trial gets the same seed in any
// sweep that contains it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"
#include "core/trial_params.h"

namespace vigil {

struct SpecError {
  std::string path;     // JSON pointer: "/grid/comm_range/2"
  std::string message;  // "must be > 0"
};

struct SweepMap {
  std::string map;
  std::vector<int> n;
  std::vector<std::string> sources;
};

struct SweepAxis {
  std::string param;                // a TrialParams field name
  std::vector<std::string> values;  // as SetTrialParam reads them
};

// One entry of "variants": axes of its own, crossed with the grid's; and k,
// when it gives one, in place of /grid/k.
struct SweepVariant {
  bool has_k = false;           // "k" given: k_all / k below, not the spec's
  bool k_all = false;
  std::vector<int> k;
  std::vector<SweepAxis> axes;  // by name; a single value is an axis of one
  std::set<std::string> single;  // the axes given as one value, not a list
};

struct SweepSpec {
  std::string name;
  std::string description;
  std::uint64_t base_seed = 0;
  int repeats = 1;
  std::vector<SweepMap> maps;
  bool k_all = false;                  // "k": "all" — 0..n for each n
  std::vector<int> k;                  // otherwise these k for every n
  std::vector<SweepAxis> axes;         // grid axes other than k, by name
  std::vector<std::pair<std::string, std::string>> fixed;  // parameter -> value
  std::vector<SweepVariant> variants;  // empty: the grid alone
};

// What validation needs to know of a map: its source names, or nullopt when
// there is no such map.
using MapSourcesLookup = std::function<std::optional<std::vector<std::string>>(const std::string& map)>;

struct SweepLimits {
  std::uint64_t max_trials = 10'000'000;
  // The spec's text is stored with its sweep and sent back by GetSweep: a
  // few KB in practice; long axes fit as ranges.
  std::size_t max_spec_bytes = 1 << 20;
};

// A variant for people: its parameters and k as the spec gives them,
// "roles=give-up give_up_after=[100, 300] k=[2, 6]" ("(the grid)" for an
// empty one).
std::string VariantLabel(const SweepVariant& variant);

// The steps of the spec's longest trial (a "steps" axis of the grid or of a
// variant, a fixed value, or TrialParams' default), with the spec path that
// gives it ("" for the default). Servers bound trial length with it. The spec must be valid.
struct LongestTrial {
  int steps = 0;
  std::string path;
};
LongestTrial LongestTrialOf(const SweepSpec& spec);

// A description is a note for people, stored and shown with its sweep.
constexpr std::size_t kMaxDescriptionBytes = 10'000;

// Parses and validates a spec; on failure every error is listed, one
// "path: message" per line. Rules between parameters (onset_max < steps)
// are checked for every combination of the grid, however many there are,
// without enumerating them (TrialParamRules). With a lookup, maps and sources are checked and
// "sources": "all" is expanded; without one, "all" is refused.
Result<SweepSpec> ParseSweepSpec(std::string_view json, const MapSourcesLookup& maps,
                                 const SweepLimits& limits = {});
// The same, returning the errors as a list (empty when valid).
std::vector<SpecError> ValidateSweepSpec(std::string_view json, const MapSourcesLookup& maps,
                                         SweepSpec* out, const SweepLimits& limits = {});

struct SweepTrial {
  std::uint64_t index = 0;
  int repeat = 0;
  TrialParams params;  // seed already derived
};

// Thread-safe: Trial() keeps its last decoded configuration per thread.
class SweepPlan {
 public:
  explicit SweepPlan(SweepSpec spec);

  const SweepSpec& spec() const { return spec_; }
  std::uint64_t size() const { return total_; }
  SweepTrial Trial(std::uint64_t index) const;

  // Trials per (map, n), in expansion order.
  struct Block {
    std::string map;
    int n;
    std::uint64_t first, count;
  };
  const std::vector<Block>& blocks() const { return blocks_; }

  // The trials of variant `variant` (an index into spec().variants; 0 for
  // a spec without variants) in every block.
  std::uint64_t VariantSize(std::size_t variant) const;

 private:
  // A variant as expansion reads it: its k and every axis (the grid's and
  // its own) in name order. A spec without variants has one, the grid.
  struct Arm {
    bool k_all = false;
    std::vector<int> k;
    std::vector<SweepAxis> axes;
    std::uint64_t per_k = 1;  // repeats x the product of the axes' sizes
    std::uint64_t Count(int n) const { return per_k * (k_all ? n + 1 : k.size()); }
  };
  // Trial `index`'s parameters but its seed (the repeat's configuration).
  TrialParams Configuration(std::uint64_t index) const;

  SweepSpec spec_;
  std::uint64_t id_;  // this plan among all, for a thread's cache of its last configuration
  std::vector<Arm> arms_;
  std::vector<Block> blocks_;
  std::vector<std::size_t> block_map_;  // blocks_[b]'s index in spec_.maps
  // Per block: where each arm starts within one source's trials, and (last)
  // one source's trials: prefix sums of Arm::Count(n).
  std::vector<std::vector<std::uint64_t>> arm_first_;
  std::vector<std::uint64_t> arm_total_;  // each arm's trials in all blocks
  std::uint64_t total_ = 0;
};

// The seed of a trial: see the file comment.
std::uint64_t TrialSeed(std::uint64_t base_seed, const TrialParams& params, int repeat);

// Built-in specs: "paper" (Table 1, 87,480 trials) and "demo" (small), the
// text of presets/NAME.json, compiled in (core/sweep_presets.cc.in).
std::optional<std::string> PresetSpecJson(const std::string& name);
std::vector<std::string> PresetNames();

}  // namespace vigil
