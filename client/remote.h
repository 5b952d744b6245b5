// Remote: how a `vigil` command reaches vigild — the options every remote
// command takes (--server, --token-file, --tls-ca), the channel, each call's
// context with the token — and the mapping of a failed call to an exit code.
// Shared by the remote commands (one file per command or family, wired in
// the order of `vigil --help` by remote_commands.cc) and `vigil report
// --sweep` (report_command.cc).
//
// The set-up every remote command repeats lives here once: the subcommand
// with its Remote options and exit code (AddRemoteCommand), the sweep id
// argument and its parse (AddSweepIdArgument, ParseSweepId), and one unary
// call with its context and error mapping (CallRemote).
//
// The server address comes from --server, else VIGIL_SERVER, else
// 127.0.0.1:50051.
#pragma once

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

#include "client/cli_common.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil::cli {

inline constexpr int kExitUnavailable = 5;      // vigild cannot be reached
inline constexpr int kExitUnauthenticated = 6;  // vigild refused the token (or its absence)

struct Remote {
  std::string server, token_file, tls_ca;
  std::string token;
  void Add(CLI::App& cmd);
  // Null, with exit_code set after printing why, when the token or CA file
  // is unusable. Reads the token and TLS files once. The channel tries to
  // reconnect to a vigild it lost at least every second (gRPC's default
  // backoff grows to two minutes), so that a watch resumes soon after a
  // restart (Reconnect).
  std::shared_ptr<grpc::Channel> Channel(int& exit_code);
  // A stub of Service on Channel(); null under the same conditions.
  template <typename Service>
  std::unique_ptr<typename Service::Stub> Stub(int& exit_code) {
    auto channel = Channel(exit_code);
    return channel ? Service::NewStub(channel) : nullptr;
  }
  // A call's context, carrying the token and a deadline (0: none, for streams).
  std::unique_ptr<grpc::ClientContext> Ctx(int seconds = 30) const;
};

// Prints "vigil: <message>" and returns the exit code for the call's status.
int RpcFail(const grpc::Status& s);

// Rides out a restart of vigild for a command that follows something for a
// long time (`vigil watch`, `submit --watch`), the way workers do: a stream
// that ends as a restart ends it (UNAVAILABLE: vigild is gone or shutting
// down; CANCELLED: vigild cancelled it, since the command never cancels its
// own) is opened again after a backoff (100 ms doubling to 2 s, jittered),
// until a message comes or the outage has lasted `limit`. Only once vigild
// has answered this command: a vigild that was never reached fails at once
// (exit 5), as every remote command does. The channel itself tries to
// reconnect at least every second (Remote::Channel), so the stream resumes
// within about two seconds of vigild answering again.
class Reconnect {
 public:
  // `reached`: vigild has answered this command already (submit --watch).
  Reconnect(std::chrono::milliseconds limit, bool reached);
  // A message came: vigild answers. True when that ends an outage.
  bool Heard();
  // The stream ended with `s` (not OK). True, after the backoff's wait, when
  // it is worth opening again; false when `s` is not a restart's, vigild was
  // never reached, or the outage has lasted `limit` (then gave_up()).
  bool Retry(const grpc::Status& s);
  bool gave_up() const { return gave_up_; }
  bool out() const { return out_; }  // in an outage: the last stream failed
  // How long the current (or last) outage has lasted.
  double outage_seconds() const;
  // Is this failure one a restarting vigild causes?
  static bool Restartish(const grpc::Status& s);

 private:
  std::chrono::milliseconds limit_;
  bool reached_;
  bool out_ = false, gave_up_ = false;
  std::chrono::steady_clock::time_point since_, until_;
  std::chrono::milliseconds next_{100};
};

// A sweep's trial table as `vigil export` writes it: the server's header,
// then every stored CSV line, each passed to `sink` with its newline.
// `rows` counts the lines. An unknown id fails (GetSweep) before `sink` is
// called at all.
grpc::Status StreamSweepCsv(v1::SweepService::Stub& stub, const Remote& remote, std::int64_t id,
                            const std::function<void(std::string_view)>& sink, long long& rows);

// Adds subcommand `name` to `app` with the Remote options of
// `options->remote` (first, so that every remote command's help starts
// alike). When it runs, `run(*options)` returns its exit code, which is
// stored in `exit_code`. Returns the subcommand, for its own options.
template <typename Options, typename Run>
CLI::App* AddRemoteCommand(CLI::App& app, int& exit_code, const std::string& name, const std::string& help,
                           std::shared_ptr<Options> options, Run run) {
  CLI::App* cmd = app.add_subcommand(name, help);
  options->remote.Add(*cmd);
  cmd->final_callback([options, run, &exit_code] { exit_code = run(*options); });
  return cmd;
}

// The required positional argument holding a sweep id as typed; parsed
// when the command runs (ParseSweepId), so that its error is vigil's own.
void AddSweepIdArgument(CLI::App& cmd, std::string& id, const std::string& name = "id");

// `text` as a sweep id: kExitOk and `id` set, or kExitUsage after printing
// that it is not a positive integer.
int ParseSweepId(const std::string& text, std::int64_t& id);

// One unary call: `call(ctx)` makes it on a fresh context of `remote` (the
// token; a deadline of `seconds`, 0 for none). kExitOk when it succeeded;
// else prints why and returns its exit code (RpcFail).
template <typename Call>
int CallRemote(const Remote& remote, int seconds, Call&& call) {
  auto ctx = remote.Ctx(seconds);
  const grpc::Status st = call(ctx.get());
  return st.ok() ? kExitOk : RpcFail(st);
}

// Each adds one remote subcommand (its own file, named for it);
// RegisterRemoteCommands (cli_common.h) calls them in the order of
// `vigil --help`.
void RegisterSubmitCommand(CLI::App& app, int& exit_code);   // submit_command.cc
void RegisterWatchCommand(CLI::App& app, int& exit_code);    // submit_command.cc
void RegisterListCommand(CLI::App& app, int& exit_code);     // sweep_commands.cc
void RegisterStatusCommand(CLI::App& app, int& exit_code);   // sweep_commands.cc
void RegisterCancelCommand(CLI::App& app, int& exit_code);   // sweep_commands.cc
void RegisterResultsCommand(CLI::App& app, int& exit_code);  // results_commands.cc
void RegisterExportCommand(CLI::App& app, int& exit_code);   // results_commands.cc
void RegisterTrialCommand(CLI::App& app, int& exit_code);    // trial_command.cc
void RegisterWorkersCommand(CLI::App& app, int& exit_code);  // workers_command.cc
void RegisterMapsCommand(CLI::App& app, int& exit_code);     // maps_command.cc

}  // namespace vigil::cli
