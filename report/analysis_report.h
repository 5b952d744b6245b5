// The analysis report's writers: an AnalysisReport (core/analysis.h) as a
// terminal table for people, as JSON for programs and as CSV for pandas.
// `vigil analyze` prints one of them; vigild serves the JSON and the table
// of a sweep's analysis (server/sweep_reports.h).
//
// The names they print come from a trial table that may be hostile: the
// table and the CSV write each one as TerminalSafe does (core/printable.h:
// a control character as \u{1B}, a byte that is not UTF-8 as \xFF, '\\'
// doubled), the CSV quoting a field that holds ',' or '"' (RFC 4180); JSON
// escapes the C0 controls itself and writes a byte that is not UTF-8 as
// U+FFFD.
#pragma once

#include <string>

#include "core/analysis.h"

namespace vigil {

std::string ReportTable(const AnalysisReport& r);
std::string ReportJson(const AnalysisReport& r);
std::string ReportCsv(const AnalysisReport& r);

}  // namespace vigil
