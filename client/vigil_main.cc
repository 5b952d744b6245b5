// vigil: the command line. Each subcommand lives in its own file and
// registers itself here; this file only wires them and turns CLI11's parse
// errors into the documented exit codes.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "client/cli_common.h"

int main(int argc, char** argv) {
  CLI::App app{"vigil — heterogeneous multi-robot patrol and emitter-search simulation"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vigil 0.1.0");
  int exit_code = vigil::cli::kExitOk;
  vigil::cli::RegisterSignalCommand(app, exit_code);
  vigil::cli::RegisterSimCommand(app, exit_code);
  vigil::cli::RegisterSweepCommand(app, exit_code);
  vigil::cli::RegisterAnalyzeCommand(app, exit_code);
  vigil::cli::RegisterReportCommand(app, exit_code);
  vigil::cli::RegisterRemoteCommands(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return vigil::cli::kExitUsage;
  }
  return exit_code;
}
