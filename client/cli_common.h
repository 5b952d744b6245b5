// What every `vigil` subcommand shares: exit codes, error reporting, and the
// map search path options.
//
// Exit codes are part of the interface (docs/CLI.md); scripts rely on them.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "catalog/map_catalog.h"
#include "core/status.h"

namespace vigil::cli {

enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,     // the command ran and failed (I/O, a server error)
  kExitUsage = 2,       // bad command line (CLI11's own parse errors too)
  kExitBadInput = 3,    // an input file or value is invalid
  kExitNotFound = 4,    // a named map, source or file does not exist
};

// Prints "vigil: <message>" to stderr, its control characters escaped
// (TerminalSafe, core/printable.h; line breaks kept), and maps the Status to
// an exit code.
int Fail(const Status& s);

struct MapPathOptions {
  std::vector<std::string> dirs;
  void Add(CLI::App& cmd);
  MapCatalog Catalog() const { return MapCatalog(MapCatalog::StandardSearchPath(dirs)); }
};

// `spec` names a source of the bundle, or is "X,Y" in metres; empty means
// the bundle's first source. Errors name the --source option.
Result<SignalSource> ResolveSource(const MapBundle& b, const std::string& spec);

// Each adds one subcommand to `app`; when it runs, it stores its exit code
// in `exit_code`.
void RegisterSignalCommand(CLI::App& app, int& exit_code);
void RegisterSimCommand(CLI::App& app, int& exit_code);
void RegisterSweepCommand(CLI::App& app, int& exit_code);
void RegisterAnalyzeCommand(CLI::App& app, int& exit_code);
void RegisterReportCommand(CLI::App& app, int& exit_code);
// submit, list, status, watch, results, export, cancel, trial, workers,
// maps: the commands that ask vigild (remote_commands.cc, client/remote.h).
void RegisterRemoteCommands(CLI::App& app, int& exit_code);

// `vigil maps --local`: lists and validates the maps on `path`; returns the
// exit code (kExitBadInput when any fails to load).
int RunLocalMaps(const MapPathOptions& path, const std::string& format);

}  // namespace vigil::cli
