// TrialTable: the result table of a sweep — one row per trial with every
// parameter and every outcome — and its CSV form.
//
// The CSV starts with the columns every analysis needs, named exactly
//   map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found
// (comm_range in metres or "global"; pm and found "true"/"false"; ttf in
// steps), then the other outcomes, then every other trial parameter, then
// the per-node idleness as one ';'-separated field. It loads in pandas with
// pd.read_csv(path) and no arguments.
//
// The reader accepts any CSV with at least the twelve analysis columns, in
// any order (a file exported from pandas or another machine), and names the
// line and column of the first bad value.
#pragma once

#include <cstdint>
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
};

TrialRow MakeTrialRow(const TrialParams& p, int repeat, const TrialResult& r);

// The header line (with '\n').
std::string TrialCsvHeader();
// One CSV line (with '\n') for a trial.
std::string TrialCsvLine(std::uint64_t index, const TrialParams& p, int repeat, const TrialResult& r);

// The fields of one CSV record (RFC 4180 quoting; a trailing newline is
// ignored), as TrialCsvLine writes them.
std::vector<std::string> SplitCsvRecord(std::string_view line);

// Parses a whole CSV; `source` names it in errors ("trials.csv:17: column
// 'ttf': '-3' is not a whole number of steps >= 0").
Result<std::vector<TrialRow>> ParseTrialCsv(std::string_view text, const std::string& source);

}  // namespace vigil
