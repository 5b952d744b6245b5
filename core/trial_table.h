// TrialTable: the result table of a sweep — one row per trial with every
// parameter and every outcome — and its CSV form.
//
// The CSV starts with the columns every analysis needs, named exactly
//   map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found
// (comm_range in metres or "global"; pm and found "true"/"false"; ttf in
// steps), then the other outcomes, then every other trial parameter, then
// the per-node idleness as one ';'-separated field, and last map_sha256, the
// content hash of the map files the trial ran on (core/map_file_set.h), and
// after it patrolling_sim's patrol metrics
//   visit_idleness,visit_idleness_worst,visit_idleness_sd,visit_idleness_max,interference
// (docs/MODEL.md, "Patrol metrics"), and after them the role policy, its
// parameters and what it did
//   roles,give_up_after,recruit_rssi,recruit_cap,threshold_signal,
//   threshold_idleness,stimulus_rssi_from,stimulus_idleness_from,
//   threshold_learning,role_period,role_switches,robot_role_switches,
//   robot_search_steps
// (the last two one value per robot, ';'-separated). Columns are only ever added at the end,
// so every column keeps its position and readers that take columns by
// position keep working; a stored line with fewer fields than the header
// lacks only trailing columns (the store pads it with empty fields). It
// loads in pandas with pd.read_csv(path) and no arguments.
//
// The reader accepts any CSV with at least the twelve analysis columns, in
// any order (a file exported from pandas or another machine), and names the
// line and column of the first bad value. The role columns are optional: a
// table without them (or with empty fields) reads as roles = static with
// no switch.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "core/trial_params.h"

namespace vigil {

// What the analysis reads of a trial.
struct TrialRow {
  std::string map;
  int n = 0;
  int k = 0;
  std::string algorithm;
  std::string comm_range;  // "4", "global": the grouping key, as text
  bool pm = false;
  std::string source;
  int repeat = 0;
  std::uint64_t seed = 0;
  double idleness = 0;
  double ttf = 0;
  bool found = false;
  std::string map_sha256;  // the map's content hash; "" when unknown (a CSV without the column)
  // The role policy and its own parameters (RoleConfigOf); "static" and ""
  // for a line stored without them. role_switches: the trial's role changes.
  std::string roles = "static";
  std::string role_config;
  int role_switches = 0;
};

// Every field but map_sha256, which the caller knows from the map it ran on.
TrialRow MakeTrialRow(const TrialParams& p, int repeat, const TrialResult& r);

// The header line (with '\n').
std::string TrialCsvHeader();
// One CSV line (with '\n') for a trial run on the map whose content hash is
// map_sha256 (MapBundle::sha256()).
std::string TrialCsvLine(std::uint64_t index, const TrialParams& p, int repeat, const TrialResult& r,
                         const std::string& map_sha256);

// A real number as the table writes it (10 significant digits).
std::string TrialCsvReal(double v);

// Why an outcome is not one a trial of params `p` can have: the first wrong
// field ("idleness", "ttf", ...) and what is wrong with it. Idleness values
// finite, in 0..p.steps (no node waits longer than the trial), with
// max_idleness >= idleness; onset in p.onset_min..p.onset_max;
// search_steps in 0..p.n * p.steps (robot-steps); found: found_step in
// onset..steps and found_by "searcher" or "patroller"; not found:
// found_step -1 and found_by ""; ttf = found_step - onset, or steps - onset
// when not found (censored); the visit_idleness values in 0..p.steps with
// visit_idleness <= visit_idleness_worst <= visit_idleness_max (a whole
// number of steps); interference in 0..p.n * p.steps when interference_distance > 0 (else not checked: not stored);
// role_switches in 0..p.n * p.steps (0 under roles = static);
// robot_role_switches and robot_search_steps one value per robot (p.n),
// each in 0..p.steps, summing to role_switches and search_steps;
// node_idleness one value per node of the map:
// `nodes` of them, or, when the caller does not know the count (nodes < 0),
// at most kMaxTrialNodes. vigild holds the outcomes workers report to it.
struct OutcomeFault {
  std::string field;
  std::string why;
};
constexpr int kMaxTrialNodes = 65536;
std::optional<OutcomeFault> FindOutcomeFault(const TrialResult& r, const TrialParams& p, int nodes = -1);

// The fields of one CSV record (RFC 4180 quoting; a trailing newline is
// ignored), as TrialCsvLine writes them.
std::vector<std::string> SplitCsvRecord(std::string_view line);

// Parses a whole CSV; `source` names it in errors ("trials.csv:17: column
// 'ttf': '-3' is not a whole number of steps >= 0").
Result<std::vector<TrialRow>> ParseTrialCsv(std::string_view text, const std::string& source);

}  // namespace vigil
