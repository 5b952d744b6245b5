// The commands that talk to vigild over gRPC, wired in the order `vigil
// --help` lists them. Each lives in a file named for it or its family and
// is a thin wrapper over one or two calls of proto/vigil/v1/vigil.proto;
// the server does the work. How they reach vigild, and the set-up they
// share, is client/remote.h: --server, else VIGIL_SERVER, else
// 127.0.0.1:50051; a server that cannot be reached exits 5.
#include "client/cli_common.h"
#include "client/remote.h"

namespace vigil::cli {

void RegisterRemoteCommands(CLI::App& app, int& exit_code) {
  RegisterSubmitCommand(app, exit_code);
  RegisterListCommand(app, exit_code);
  RegisterStatusCommand(app, exit_code);
  RegisterWatchCommand(app, exit_code);
  RegisterResultsCommand(app, exit_code);
  RegisterExportCommand(app, exit_code);
  RegisterCancelCommand(app, exit_code);
  RegisterTrialCommand(app, exit_code);
  RegisterWorkersCommand(app, exit_code);
  RegisterMapsCommand(app, exit_code);
}

}  // namespace vigil::cli
