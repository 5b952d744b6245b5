// Remote: how a `vigil` command reaches vigild — the options every remote
// command takes (--server, --token-file, --tls-ca), the channel, each call's
// context with the token — and the mapping of a failed call to an exit code.
// Shared by the remote commands (remote_commands.cc) and `vigil report
// --sweep` (report_command.cc).
//
// The server address comes from --server, else VIGIL_SERVER, else
// 127.0.0.1:50051.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil::cli {

inline constexpr int kExitUnavailable = 5;      // vigild cannot be reached
inline constexpr int kExitUnauthenticated = 6;  // vigild refused the token (or its absence)

struct Remote {
  std::string server, token_file, tls_ca;
  std::string token;
  void Add(CLI::App& cmd);
  // Null, with exit_code set after printing why, when the token or CA file
  // is unusable. Reads the token and TLS files once.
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

// A sweep's trial table as `vigil export` writes it: the server's header,
// then every stored CSV line, each passed to `sink` with its newline.
// `rows` counts the lines. An unknown id fails (GetSweep) before `sink` is
// called at all.
grpc::Status StreamSweepCsv(v1::SweepService::Stub& stub, const Remote& remote, std::int64_t id,
                            const std::function<void(std::string_view)>& sink, long long& rows);

}  // namespace vigil::cli
