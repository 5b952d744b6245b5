// How a `vigil` command reaches vigild, and the set-up every remote command
// shares (client/remote.h says what each piece promises).
#include "client/remote.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "client/cli_common.h"
#include "core/printable.h"
#include "core/trial_table.h"
#include "proto/rpc_credentials.h"

namespace vigil::cli {

void Remote::Add(CLI::App& cmd) {
  cmd.add_option("--server", server, "vigild address (default: $VIGIL_SERVER or 127.0.0.1:50051)");
  cmd.add_option("--token-file", token_file, "File holding vigild's token (else $VIGIL_TOKEN_FILE, $VIGIL_TOKEN)");
  cmd.add_option("--tls-ca", tls_ca, "PEM CA certificate: talk TLS to vigild (else $VIGIL_TLS_CA)");
}

std::shared_ptr<grpc::Channel> Remote::Channel(int& exit_code) {
  std::string addr = server;
  if (addr.empty()) {
    const char* env = std::getenv("VIGIL_SERVER");
    addr = env && *env ? env : "127.0.0.1:50051";
  }
  auto t = LoadToken(token_file);
  auto creds = ClientChannelCredentials(tls_ca);
  if (!t.ok() || !creds.ok()) {
    exit_code = Fail(!t.ok() ? t.status() : creds.status());
    return nullptr;
  }
  token = t.value();
  return grpc::CreateChannel(addr, creds.value());
}

std::unique_ptr<grpc::ClientContext> Remote::Ctx(int seconds) const {
  auto c = std::make_unique<grpc::ClientContext>();
  if (seconds > 0) c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(seconds));
  if (!token.empty()) c->AddMetadata("authorization", BearerValue(token));
  return c;
}

void AddSweepIdArgument(CLI::App& cmd, std::string& id, const std::string& name) {
  cmd.add_option(name, id, "Sweep id")->required();
}

int ParseSweepId(const std::string& text, std::int64_t& id) {
  try {
    std::size_t used = 0;
    id = std::stoll(text, &used);
    if (used == text.size() && id > 0) return kExitOk;
  } catch (const std::exception&) {
  }
  std::fprintf(stderr, "vigil: sweep id '%s' is not a positive integer\n", text.c_str());
  return kExitUsage;
}

int RpcFail(const grpc::Status& s) {
  std::fprintf(stderr, "vigil: %s\n", TerminalSafe(s.error_message(), true).c_str());
  switch (s.error_code()) {
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
      return kExitBadInput;
    case grpc::StatusCode::NOT_FOUND:
      return kExitNotFound;
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return kExitUnavailable;
    case grpc::StatusCode::UNAUTHENTICATED:
      return kExitUnauthenticated;
    default:
      return kExitFailure;
  }
}

grpc::Status StreamSweepCsv(v1::SweepService::Stub& stub, const Remote& remote, std::int64_t id,
                            const std::function<void(std::string_view)>& sink, long long& rows) {
  rows = 0;
  // The server's header (it wrote the rows), and an unknown id refused
  // before anything is written.
  v1::GetSweepRequest get;
  get.set_id(id);
  get.set_view(v1::SWEEP_VIEW_BASIC);  // not the spec: it can be a megabyte
  v1::GetSweepResponse sweep;
  auto get_ctx = remote.Ctx();
  if (grpc::Status st = stub.GetSweep(get_ctx.get(), get, &sweep); !st.ok()) return st;
  sink(sweep.csv_header().empty() ? TrialCsvHeader() : sweep.csv_header());
  v1::StreamTrialResultsRequest req;
  req.set_sweep_id(id);
  auto ctx = remote.Ctx(600);
  auto reader = stub.StreamTrialResults(ctx.get(), req);
  v1::TrialResult r;
  std::string line;
  // A long line comes in pieces (csv_line_continues): joined here.
  bool continued = false;
  while (reader->Read(&r)) {
    if (!continued) line.clear();
    line += r.csv_line();
    continued = r.csv_line_continues();
    if (continued) continue;
    line += '\n';
    sink(line);
    ++rows;
  }
  return reader->Finish();
}

}  // namespace vigil::cli
