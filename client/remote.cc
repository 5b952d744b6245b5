// How a `vigil` command reaches vigild, and the set-up every remote command
// shares (client/remote.h says what each piece promises).
#include "client/remote.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <random>
#include <string>
#include <thread>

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
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  return grpc::CreateCustomChannel(addr, creds.value(), args);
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

Reconnect::Reconnect(std::chrono::milliseconds limit, bool reached) : limit_(limit), reached_(reached) {}

bool Reconnect::Restartish(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::UNAVAILABLE || s.error_code() == grpc::StatusCode::CANCELLED;
}

bool Reconnect::Heard() {
  reached_ = true;
  next_ = std::chrono::milliseconds(100);
  if (!out_) return false;
  out_ = false;
  until_ = std::chrono::steady_clock::now();
  return true;
}

bool Reconnect::Retry(const grpc::Status& s) {
  if (!reached_ || !Restartish(s) || limit_.count() <= 0) return false;
  const auto now = std::chrono::steady_clock::now();
  if (!out_) {
    out_ = true;
    since_ = now;
  }
  until_ = now;
  if (now - since_ >= limit_) {
    gave_up_ = true;
    return false;
  }
  // d/2 plus a random part of d/2, so that the watches of many hosts do not
  // come back in lockstep; never past the limit.
  static std::mt19937_64 rng{std::random_device{}()};
  const auto half = next_.count() / 2;
  auto wait = std::chrono::milliseconds(half + static_cast<std::int64_t>(rng() % (half + 1)));
  wait = std::min(wait, std::chrono::duration_cast<std::chrono::milliseconds>(since_ + limit_ - now));
  next_ = std::min(next_ * 2, std::chrono::milliseconds(2000));
  std::this_thread::sleep_for(wait);
  until_ = std::chrono::steady_clock::now();
  return true;
}

double Reconnect::outage_seconds() const {
  return std::chrono::duration<double>((out_ ? std::chrono::steady_clock::now() : until_) - since_).count();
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
