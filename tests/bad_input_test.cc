// Bad input through both of vigild's front doors. A real vigild
// on loopback, started with small limits (--max-trials 1000,
// --max-request-bytes 65536), gets malformed requests through gRPC (the
// generated stubs) and through REST (cpp-httplib's client, and a raw socket
// for what that client will not send). Every case must
//   - be refused with the right gRPC code / HTTP status (REST errors in the
//     {"error": {"code", "http", "message", "field"}} shape),
//   - say which field is wrong (a JSON path like "/maps/0/map", or "id",
//     "bootstrap", ...), in a message of reasonable size,
//   - leave the server serving (a GetSweep or GET /api/v1/sweeps/1 right
//     after it succeeds),
//   - leave the database as it was: its sweeps, trials, counts and workers
//     read through a second, read-only SQLite connection before and after
//     each case and around the whole batch. (workers.last_seen_ms is left
//     out: any call of a registered worker refreshes it, by design.)
// /metrics' vigil_rejected_requests_total must grow by exactly the number
// of refused cases (but one, see GrpcCase::in_metrics). A second vigild with a token checks that a missing or
// wrong token is refused before anything else, and says nothing more.
#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sqlite3.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "tests/process.h"
#include "tests/vigild_process.h"
#include "tests/test_util.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil {
namespace {

using Json = nlohmann::json;
using test_util::Process;
using test_util::ScratchDir;
using test_util::Vigild;

const std::string kVigild = VIGILD_PATH;
const std::string kMaps = VIGIL_SHARED_MAPS_DIR;
constexpr std::int64_t kUnknownId = 987654;
// Longer than any message a person should have to read.
constexpr std::size_t kMaxMessageBytes = 4096;

// ------------------------------------------------------------ specs

// The valid spec every malformed one is made from: one trial.
Json BaseSpec() {
  return Json::parse(R"({"name": "bad-input", "base_seed": 1, "repeats": 1,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
    "grid": {"k": [2]}, "fixed": {"steps": 2000}})");
}

std::string With(const std::function<void(Json&)>& edit) {
  Json j = BaseSpec();
  edit(j);
  return j.dump();
}

std::string WithMap(const std::string& map) {
  return With([&](Json& j) { j["maps"][0]["map"] = map; });
}

// A malformed spec: refused as INVALID_ARGUMENT / 400 naming `field` (the
// JSON path, "/" for the document as a whole) with every `contains`.
struct SpecCase {
  std::string name;
  std::string text;
  std::string field;
  std::vector<std::string> contains;
};

std::vector<SpecCase> SpecCases() {
  std::vector<SpecCase> c;
  const std::string base = BaseSpec().dump();
  // Broken JSON: the line and column of the problem.
  c.push_back({"truncated JSON", base.substr(0, 40), "/", {"not valid JSON at line 1, column 41"}});
  c.push_back({"trailing comma", "{\n  \"name\": \"x\",\n}", "/", {"not valid JSON at line 3, column 1"}});
  c.push_back({"a JSON array, not an object", "[1, 2]", "/", {"must be a JSON object"}});
  c.push_back({"a bare number", "42", "/", {"must be a JSON object"}});
  c.push_back({"a bare string", "\"spec\"", "/", {"must be a JSON object"}});
  c.push_back({"null", "null", "/", {"must be a JSON object"}});
  c.push_back({"whitespace only", " \n ", "/", {"not valid JSON at line 2"}});
  c.push_back({"binary garbage", std::string("\x00\x01\x02\x03garbage", 11), "/",
               {"not valid JSON at line 1, column 1", "NUL"}});
  c.push_back({"a NUL byte and garbage after a valid spec", base + std::string("\0garbage", 8), "/",
               {"not valid JSON at line 1, column " + std::to_string(base.size() + 1), "NUL"}});
  c.push_back({"invalid UTF-8 in a string", R"({"name": "bad)" + std::string("\xff\xfe") + R"(", "base_seed": 1})", "/",
               {"not valid JSON at line 1", "UTF-8"}});
  c.push_back({"invalid UTF-8 in a map name",
               base.substr(0, base.find("cumberland")) + "cumber\xff\xfeland" +
                   base.substr(base.find("cumberland") + 10),
               "/", {"not valid JSON", "UTF-8"}});
  c.push_back({"nesting 30000 deep, unclosed", std::string(30000, '['), "/", {"not valid JSON"}});
  c.push_back({"a name nested 30000 deep",
               R"({"name": )" + std::string(30000, '[') + std::string(30000, ']') +
                   R"(, "base_seed": 1, "repeats": 1, "maps": [{"map": "cumberland", "n": [6]}], "grid": {"k": [2]}})",
               "/name", {"non-empty string"}});
  // Wrong types.
  c.push_back({"repeats as a string", With([](Json& j) { j["repeats"] = "3"; }), "/repeats", {"integer"}});
  c.push_back({"repeats 1e400", R"({"name": "x", "base_seed": 1, "repeats": 1e400})", "/", {"not valid JSON"}});
  c.push_back({"n as strings", With([](Json& j) { j["maps"][0]["n"] = {"6"}; }), "/maps/0/n/0", {"integer"}});
  c.push_back({"k true", With([](Json& j) { j["grid"]["k"] = true; }), "/grid/k", {"list"}});
  c.push_back({"base_seed -1", With([](Json& j) { j["base_seed"] = -1; }), "/base_seed", {"unsigned 64-bit"}});
  c.push_back({"base_seed 1.5", With([](Json& j) { j["base_seed"] = 1.5; }), "/base_seed", {"unsigned 64-bit"}});
  c.push_back({"base_seed 2^64", R"({"name": "x", "base_seed": 18446744073709551616, "repeats": 1,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}], "grid": {"k": [2]}})",
               "/base_seed", {"unsigned 64-bit"}});
  c.push_back({"steps as a word", With([](Json& j) { j["fixed"]["steps"] = "lots"; }), "/fixed/steps", {"lots"}});
  c.push_back({"name empty", With([](Json& j) { j["name"] = ""; }), "/name", {"non-empty"}});
  c.push_back({"name 300 characters", With([](Json& j) { j["name"] = std::string(300, 'x'); }), "/name",
               {"at most 200"}});
  c.push_back({"maps not a list", With([](Json& j) { j["maps"] = "cumberland"; }), "/maps", {"non-empty list"}});
  c.push_back({"maps empty", With([](Json& j) { j["maps"] = Json::array(); }), "/maps", {"non-empty list"}});
  c.push_back({"grid missing", With([](Json& j) { j.erase("grid"); }), "/grid", {"required"}});
  c.push_back({"sources a word", With([](Json& j) { j["maps"][0]["sources"] = "some"; }), "/maps/0/sources",
               {"\"all\""}});
  // Team sizes.
  c.push_back({"n -1", With([](Json& j) { j["maps"][0]["n"] = {-1}; }), "/maps/0/n/0", {"between 1 and 1000"}});
  c.push_back({"n 0", With([](Json& j) { j["maps"][0]["n"] = {0}; }), "/maps/0/n/0", {"between 1 and 1000"}});
  c.push_back({"n 100000", With([](Json& j) { j["maps"][0]["n"] = {100000}; }), "/maps/0/n/0",
               {"between 1 and 1000"}});
  c.push_back({"n a range of 100000",
               With([](Json& j) { j["maps"][0]["n"] = {{"from", 1}, {"to", 100000}}; }), "/maps/0/n", {"too long"}});
  c.push_back({"k > N", With([](Json& j) { j["grid"]["k"] = {7}; }), "/grid/k", {"7 exceeds N = 6"}});
  c.push_back({"k -1", With([](Json& j) { j["grid"]["k"] = {-1}; }), "/grid/k", {"'-1'"}});
  c.push_back({"k listed twice", With([](Json& j) { j["grid"]["k"] = {1, 1}; }), "/grid/k", {"listed twice"}});
  // Unknown names.
  c.push_back({"unknown map", WithMap("atlantis"), "/maps/0/map", {"unknown map 'atlantis'"}});
  c.push_back({"unknown source", With([](Json& j) { j["maps"][0]["sources"] = {"basement"}; }), "/maps/0/sources/0",
               {"no source 'basement'"}});
  c.push_back({"unknown algorithm", With([](Json& j) { j["grid"]["algorithm"] = {"pso", "aco"}; }),
               "/grid/algorithm/1", {"aco"}});
  c.push_back({"unknown algorithm in fixed", With([](Json& j) { j["fixed"]["algorithm"] = "aco"; }),
               "/fixed/algorithm", {"aco"}});
  c.push_back({"unknown grid parameter", With([](Json& j) { j["grid"]["warp"] = {1, 2}; }), "/grid/warp",
               {"unknown parameter"}});
  c.push_back({"unknown fixed parameter", With([](Json& j) { j["fixed"]["warp"] = 9; }), "/fixed/warp",
               {"unknown parameter"}});
  c.push_back({"unknown top-level key", With([](Json& j) { j["bogus"] = 1; }), "/bogus", {"unknown key"}});
  c.push_back({"unknown key in a map entry", With([](Json& j) { j["maps"][0]["size"] = 3; }), "/maps/0/size",
               {"unknown key"}});
  c.push_back({"seed in fixed", With([](Json& j) { j["fixed"]["seed"] = 3; }), "/fixed/seed", {"base_seed"}});
  c.push_back({"n in grid", With([](Json& j) { j["grid"]["n"] = {6}; }), "/grid/n", {"per map"}});
  // Values a parameter refuses.
  c.push_back({"comm_range -1", With([](Json& j) { j["grid"]["comm_range"] = {-1}; }), "/grid/comm_range/0",
               {"-1"}});
  c.push_back({"range with step 0",
               With([](Json& j) { j["grid"]["comm_range"] = {{"from", 1}, {"to", 2}, {"step", 0}}; }),
               "/grid/comm_range/step", {"> 0"}});
  // A count of values past int64 is reported as a number, not an overflow.
  c.push_back({"range with step 1e-300",
               With([](Json& j) { j["grid"]["comm_range"] = {{"from", 1}, {"to", 2}, {"step", 1e-300}}; }),
               "/grid/comm_range", {"a range of 1e+300 values is too long"}});
  // Limits.
  c.push_back({"grid over the trial limit",
               With([](Json& j) {
                 j["repeats"] = 1000;
                 j["grid"]["k"] = {0, 1, 2};
               }),
               "/", {"3000 trials", "over the limit of 1000"}});
  c.push_back({"repeats 10 million", With([](Json& j) { j["repeats"] = 10'000'000; }), "/repeats",
               {"between 1 and 1000000"}});
  // Maps are names, never paths.
  c.push_back({"map ../x", WithMap("../x"), "/maps/0/map", {"'../x'"}});
  c.push_back({"map /etc/passwd", WithMap("/etc/passwd"), "/maps/0/map", {"'/etc/passwd'"}});
  c.push_back({"map maps/../../etc/passwd", WithMap("maps/../../etc/passwd"), "/maps/0/map",
               {"'maps/../../etc/passwd'"}});
  c.push_back({"map ..", WithMap(".."), "/maps/0/map", {"'..'"}});
  c.push_back({"map a 30000-character name", WithMap(std::string(30000, 'm')), "/maps/0/map", {"unknown map 'mmm"}});
  // Repeated keys, which a JSON parser would silently collapse.
  c.push_back({"duplicate key", base.substr(0, base.size() - 1) + R"(, "repeats": 2})", "/repeats",
               {"duplicate key"}});
  c.push_back({"duplicate key in a map entry",
               R"({"name": "x", "base_seed": 1, "repeats": 1, "grid": {"k": [2]},
                   "maps": [{"map": "cumberland", "n": [6], "n": [12]}]})",
               "/maps/0/n", {"duplicate key"}});
  // Many problems at once: listed, but in a message of bounded size.
  c.push_back({"3000 unknown keys",
               With([](Json& j) {
                 for (int i = 0; i < 3000; ++i) {
                   std::string key = "p";
                   key += std::to_string(i);
                   j["fixed"][key] = i;
                 }
               }),
               "/fixed/p0", {"/fixed/p1: ", "(and 2980 more problems)"}});
  return c;
}

// ------------------------------------------------------------ vigild

bool HasLine(const std::string& text, const std::string& prefix) {
  return text.rfind(prefix, 0) == 0 || text.find("\n" + prefix) != std::string::npos;
}

// What the database holds, as text: everything but workers' liveness.
std::string Snapshot(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string e = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return "error: cannot open " + path + ": " + e;
  }
  sqlite3_busy_timeout(db, 5000);
  std::string out;
  for (const char* q : {"SELECT * FROM sweeps ORDER BY id", "SELECT * FROM sweep_counts ORDER BY sweep_id",
                        "SELECT sweep_id, state, count(*) FROM trials GROUP BY sweep_id, state ORDER BY 1, 2",
                        "SELECT * FROM trials ORDER BY sweep_id, idx",
                        "SELECT id, name, host, threads, registered_ms FROM workers ORDER BY id"}) {
    out += std::string("-- ") + q + "\n";
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, q, -1, &st, nullptr) != SQLITE_OK) {
      out += std::string("error: ") + sqlite3_errmsg(db) + "\n";
      continue;
    }
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
      for (int i = 0; i < sqlite3_column_count(st); ++i) {
        const unsigned char* t = sqlite3_column_text(st, i);
        if (i) out += '|';
        out += t ? reinterpret_cast<const char*>(t) : "NULL";
      }
      out += "\n";
    }
    if (rc != SQLITE_DONE) out += std::string("error: ") + sqlite3_errmsg(db) + "\n";
    sqlite3_finalize(st);
  }
  sqlite3_close(db);
  return out;
}

// ------------------------------------------------------------ gRPC

struct GrpcApi {
  explicit GrpcApi(const std::string& address)
      : channel(grpc::CreateChannel(address, grpc::InsecureChannelCredentials())),
        sweeps(v1::SweepService::NewStub(channel)),
        trials(v1::TrialService::NewStub(channel)),
        workers(v1::WorkerService::NewStub(channel)),
        maps(v1::MapService::NewStub(channel)) {}

  // A context with a deadline and `auth` as the authorization metadata
  // ("" sends none); by default the `token` the API was given.
  std::unique_ptr<grpc::ClientContext> Ctx(const std::string* auth = nullptr) const {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(15));
    const std::string value = auth ? *auth : token.empty() ? "" : "Bearer " + token;
    if (!value.empty()) c->AddMetadata("authorization", value);
    return c;
  }

  grpc::Status CreateSweep(const std::string& spec, std::int64_t* id = nullptr) const {
    v1::CreateSweepRequest req;
    req.set_spec_json(spec);
    return CreateSweep(req, id);
  }
  grpc::Status CreateSweep(const v1::CreateSweepRequest& req, std::int64_t* id = nullptr,
                           const std::string* auth = nullptr) const {
    auto ctx = Ctx(auth);
    v1::CreateSweepResponse resp;
    grpc::Status st = sweeps->CreateSweep(ctx.get(), req, &resp);
    if (id) *id = resp.sweep().id();
    return st;
  }
  grpc::Status GetSweep(std::int64_t id, v1::GetSweepResponse* out = nullptr, const std::string* auth = nullptr) const {
    auto ctx = Ctx(auth);
    v1::GetSweepRequest req;
    req.set_id(id);
    v1::GetSweepResponse resp;
    grpc::Status st = sweeps->GetSweep(ctx.get(), req, out ? out : &resp);
    return st;
  }
  // Streams: one that sends anything is cancelled, so a bad request that
  // gets data shows as CANCELLED.
  grpc::Status WatchSweep(std::int64_t id) const {
    auto ctx = Ctx();
    v1::WatchSweepRequest req;
    req.set_id(id);
    auto reader = sweeps->WatchSweep(ctx.get(), req);
    v1::SweepProgress p;
    if (reader->Read(&p)) ctx->TryCancel();
    while (reader->Read(&p)) {
    }
    return reader->Finish();
  }
  grpc::Status StreamTrialResults(std::int64_t id) const {
    auto ctx = Ctx();
    v1::StreamTrialResultsRequest req;
    req.set_sweep_id(id);
    req.set_follow(true);
    auto reader = sweeps->StreamTrialResults(ctx.get(), req);
    v1::TrialResult r;
    if (reader->Read(&r)) ctx->TryCancel();
    while (reader->Read(&r)) {
    }
    return reader->Finish();
  }
  grpc::Status WatchTrial(std::int64_t sweep, std::int64_t index) const {
    auto ctx = Ctx();
    v1::WatchTrialRequest req;
    req.set_sweep_id(sweep);
    req.set_index(index);
    auto reader = trials->WatchTrial(ctx.get(), req);
    v1::TelemetryFrame f;
    if (reader->Read(&f)) ctx->TryCancel();
    while (reader->Read(&f)) {
    }
    return reader->Finish();
  }
  grpc::Status CancelSweep(std::int64_t id) const {
    auto ctx = Ctx();
    v1::CancelSweepRequest req;
    req.set_id(id);
    v1::CancelSweepResponse resp;
    return sweeps->CancelSweep(ctx.get(), req, &resp);
  }
  grpc::Status Results(std::int64_t id, int bootstrap) const {
    auto ctx = Ctx();
    v1::GetSweepResultsRequest req;
    req.set_id(id);
    req.set_bootstrap(bootstrap);
    v1::GetSweepResultsResponse resp;
    return sweeps->GetSweepResults(ctx.get(), req, &resp);
  }
  grpc::Status ListSweeps(int page_size, const std::string& token_text, const std::string* auth = nullptr) const {
    auto ctx = Ctx(auth);
    v1::ListSweepsRequest req;
    req.set_page_size(page_size);
    req.set_page_token(token_text);
    v1::ListSweepsResponse resp;
    return sweeps->ListSweeps(ctx.get(), req, &resp);
  }
  grpc::Status GetTrial(std::int64_t sweep, std::int64_t index, const std::string* auth = nullptr) const {
    auto ctx = Ctx(auth);
    v1::GetTrialRequest req;
    req.set_sweep_id(sweep);
    req.set_index(index);
    v1::GetTrialResponse resp;
    return trials->GetTrial(ctx.get(), req, &resp);
  }
  grpc::Status ListMaps(const std::string* auth = nullptr) const {
    auto ctx = Ctx(auth);
    v1::ListMapsResponse resp;
    return maps->ListMaps(ctx.get(), v1::ListMapsRequest(), &resp);
  }
  grpc::Status Register(const std::string& name, int threads, std::int64_t* id = nullptr,
                        const std::string* auth = nullptr,
                        v1::WorkerProtocol version = v1::WORKER_PROTOCOL_RANGES) const {
    auto ctx = Ctx(auth);
    v1::RegisterWorkerRequest req;
    req.set_name(name);
    req.set_host("test-host");
    req.set_threads(threads);
    req.set_protocol_version(version);
    v1::RegisterWorkerResponse resp;
    grpc::Status st = workers->RegisterWorker(ctx.get(), req, &resp);
    if (id) *id = resp.worker_id();
    return st;
  }
  // `leased` gets how many trials the claim's ranges hold.
  grpc::Status Claim(std::int64_t worker, int max_trials, int* leased = nullptr,
                     const std::string* auth = nullptr) const {
    auto ctx = Ctx(auth);
    v1::ClaimTrialsRequest req;
    req.set_worker_id(worker);
    req.set_max_trials(max_trials);
    v1::ClaimTrialsResponse resp;
    grpc::Status st = workers->ClaimTrials(ctx.get(), req, &resp);
    if (leased) {
      *leased = 0;
      for (const v1::TrialRange& r : resp.ranges()) *leased += r.count();
    }
    return st;
  }
  grpc::Status Heartbeat(std::int64_t worker, std::int64_t sweep, std::int64_t index) const {
    auto ctx = Ctx();
    v1::HeartbeatRequest req;
    req.set_worker_id(worker);
    v1::TrialRef* r = req.add_held();
    r->set_sweep_id(sweep);
    r->set_index(index);
    r->set_attempt(1);
    v1::HeartbeatResponse resp;
    return workers->Heartbeat(ctx.get(), req, &resp);
  }
  // A garbage result for (sweep, index); `stored` gets what the server says
  // it stored, duplicates included.
  grpc::Status Report(std::int64_t worker, std::int64_t sweep, std::int64_t index, int* stored) const {
    auto ctx = Ctx();
    v1::ReportResultsRequest req;
    req.set_worker_id(worker);
    v1::TrialResult* r = req.add_results();
    r->set_sweep_id(sweep);
    r->set_index(index);
    r->set_csv_line("garbage,not,a,row");
    r->set_map("../etc/passwd");
    r->set_n(-5);
    v1::ReportResultsResponse resp;
    grpc::Status st = workers->ReportResults(ctx.get(), req, &resp);
    *stored = resp.stored() + resp.duplicates();
    return st;
  }
  grpc::Status ReportFailure(std::int64_t worker, std::int64_t sweep, std::int64_t index) const {
    auto ctx = Ctx();
    v1::ReportResultsRequest req;
    req.set_worker_id(worker);
    v1::TrialFailure* f = req.add_failures();
    f->set_sweep_id(sweep);
    f->set_index(index);
    f->set_error(std::string(5000, 'e'));
    v1::ReportResultsResponse resp;
    return workers->ReportResults(ctx.get(), req, &resp);
  }
  grpc::Status GetMapBundle(const std::string& name) const {
    auto ctx = Ctx();
    v1::GetMapBundleRequest req;
    req.set_name(name);
    v1::GetMapBundleResponse resp;
    return maps->GetMapBundle(ctx.get(), req, &resp);
  }
  grpc::Status Release(std::int64_t worker, std::int64_t sweep, std::int64_t index,
                       const std::string& worker_error = "") const {
    auto ctx = Ctx();
    v1::ReleaseTrialsRequest req;
    req.set_worker_id(worker);
    req.set_worker_error(worker_error);
    v1::TrialRef* r = req.add_trials();
    r->set_sweep_id(sweep);
    r->set_index(index);
    r->set_attempt(1);
    v1::ReleaseTrialsResponse resp;
    return workers->ReleaseTrials(ctx.get(), req, &resp);
  }

  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::SweepService::Stub> sweeps;
  std::unique_ptr<v1::TrialService::Stub> trials;
  std::unique_ptr<v1::WorkerService::Stub> workers;
  std::unique_ptr<v1::MapService::Stub> maps;
  std::string token;
};

const char* CodeName(grpc::StatusCode c) {
  static const char* const names[] = {"OK",           "CANCELLED",          "UNKNOWN",
                                      "INVALID_ARGUMENT", "DEADLINE_EXCEEDED", "NOT_FOUND",
                                      "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED",
                                      "FAILED_PRECONDITION", "ABORTED",     "OUT_OF_RANGE",
                                      "UNIMPLEMENTED", "INTERNAL",          "UNAVAILABLE",
                                      "DATA_LOSS",    "UNAUTHENTICATED"};
  const int i = static_cast<int>(c);
  return i >= 0 && i <= 16 ? names[i] : "?";
}

struct GrpcCase {
  std::string name;
  std::function<grpc::Status()> call;
  grpc::StatusCode code;
  std::vector<std::string> contains;  // in the message; a "FIELD: " must start a line
  // Whether vigild's call counter sees the refusal. One does not: a message
  // over --max-request-bytes is refused by gRPC itself before any
  // interceptor runs (a gap in /metrics, not in the refusal).
  bool in_metrics = true;
};

// ------------------------------------------------------------ REST

struct RestReply {
  int status = -1;  // -1: no reply
  std::string content_type, body, www_authenticate;
};

// One request as bytes on a fresh connection: for what httplib's client
// will not send.
RestReply RawHttp(int port, const std::string& bytes) {
  RestReply r;
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return r;
  timeval tv{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(bytes.size())) {
    close(fd);
    return r;
  }
  std::string in;
  char buf[4096];
  for (ssize_t n; (n = recv(fd, buf, sizeof buf, 0)) > 0;) {
    in.append(buf, static_cast<std::size_t>(n));
    const auto head_end = in.find("\r\n\r\n");
    if (head_end == std::string::npos) continue;
    const auto cl = in.find("Content-Length: ");
    if (cl != std::string::npos && cl < head_end &&
        in.size() >= head_end + 4 + std::stoul(in.substr(cl + 16))) {
      break;
    }
  }
  close(fd);
  if (in.rfind("HTTP/1.1 ", 0) != 0) return r;
  r.status = std::atoi(in.substr(9, 3).c_str());
  const auto head_end = in.find("\r\n\r\n");
  if (head_end != std::string::npos) r.body = in.substr(head_end + 4);
  const auto ct = in.find("Content-Type: ");
  if (ct != std::string::npos && ct < head_end) r.content_type = in.substr(ct + 14, in.find("\r\n", ct) - ct - 14);
  return r;
}

struct RestCase {
  std::string name;
  std::string method;  // GET, POST, DELETE, PUT, or RAW: `body` is the whole request
  std::string target;  // path and query
  std::string body;
  int status;
  std::string code;   // the error's "code"
  std::string field;  // the error's "field"; "" when it must have none
  std::vector<std::string> contains;
  httplib::Headers headers = {};
};

// ------------------------------------------------------------ fixture

class BadInputTest : public ::testing::Test {
 protected:
  void Start(const std::vector<std::string>& extra = {}, const std::string& token = "") {
    // Small limits, so that going over them is cheap.
    std::vector<std::string> args = {"--max-trials", "1000", "--max-request-bytes", "65536"};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<Vigild>(dir_, args);
    ASSERT_TRUE(server_->Start()) << server_->Log();
    grpc_ = std::make_unique<GrpcApi>(server_->grpc_address());
    grpc_->token = token;
    token_ = token;
    // What the cases run against: a valid sweep from each API (which also
    // shows the base spec is valid, so each case fails for its own fault)
    // and a registered worker.
    ASSERT_TRUE(grpc_->CreateSweep(BaseSpec().dump(), &sweep_).ok());
    ASSERT_EQ(sweep_, 1);
    auto posted = Rest("POST", "/api/v1/sweeps", BaseSpec().dump());
    ASSERT_EQ(posted.status, 201) << posted.body;
    ASSERT_TRUE(grpc_->Register("bad-input-worker", 1, &worker_).ok());
    ASSERT_GT(worker_, 0);
    before_ = initial_ = Snapshot(server_->db());
    ASSERT_NE(before_.find("bad-input"), std::string::npos) << before_;
    ASSERT_NE(before_.find("bad-input-worker"), std::string::npos) << before_;
    ASSERT_EQ(before_.find("error:"), std::string::npos) << before_;
  }

  httplib::Headers AuthHeaders() const {
    if (token_.empty()) return {};
    return {{"Authorization", "Bearer " + token_}};
  }

  RestReply Rest(const std::string& method, const std::string& target, const std::string& body = "",
                 const httplib::Headers* headers = nullptr) {
    if (method == "RAW") return RawHttp(server_->rest_port(), body);
    httplib::Client cli("127.0.0.1", server_->rest_port());
    cli.set_connection_timeout(5, 0);
    cli.set_read_timeout(15, 0);
    cli.set_write_timeout(15, 0);
    const httplib::Headers h = headers ? *headers : AuthHeaders();
    auto send = [&]() -> httplib::Result {
      if (method == "POST") return cli.Post(target, h, body, "application/json");
      if (method == "PUT") return cli.Put(target, h, body, "application/json");
      if (method == "DELETE") return cli.Delete(target, h);
      return cli.Get(target, h);
    };
    const httplib::Result res = send();
    RestReply r;
    if (!res) return r;
    r.status = res->status;
    r.body = res->body;
    r.content_type = res->get_header_value("Content-Type");
    r.www_authenticate = res->get_header_value("WWW-Authenticate");
    return r;
  }

  // vigil_rejected_requests_total{api="grpc"|"rest"} from /metrics.
  std::int64_t Rejected(const std::string& api) {
    const RestReply m = Rest("GET", "/metrics");
    EXPECT_EQ(m.status, 200) << m.body;
    const std::string key = "vigil_rejected_requests_total{api=\"" + api + "\"} ";
    const auto at = m.body.find(key);
    EXPECT_NE(at, std::string::npos) << m.body;
    return at == std::string::npos ? -1 : std::atoll(m.body.c_str() + at + key.size());
  }

  // vigil_requests_total{api=API, code=CODE} from /metrics, refusals only.
  std::map<std::string, std::int64_t> Refusals(const std::string& api) {
    const RestReply m = Rest("GET", "/metrics");
    std::map<std::string, std::int64_t> out;
    const std::string key = "vigil_requests_total{api=\"" + api + "\",code=\"";
    std::istringstream in(m.body);
    for (std::string line; std::getline(in, line);) {
      if (line.rfind(key, 0) != 0) continue;
      const std::string code = line.substr(key.size(), line.find('"', key.size()) - key.size());
      if (code != "OK") out[code] = std::atoll(line.c_str() + line.rfind(' ') + 1);
    }
    return out;
  }

  // The server still answers and the database has not changed.
  void ExpectServingAndUnchanged(const std::string& what) {
    v1::GetSweepResponse got;
    const grpc::Status st = grpc_->GetSweep(sweep_, &got);
    EXPECT_TRUE(st.ok()) << what << ": GetSweep after it failed: " << st.error_message() << "\n"
                         << server_->Log().substr(0, 20000);
    EXPECT_EQ(got.sweep().id(), sweep_) << what;
    const RestReply r = Rest("GET", "/api/v1/sweeps/" + std::to_string(sweep_));
    EXPECT_EQ(r.status, 200) << what << ": GET /api/v1/sweeps/1 after it: " << r.body;
    // Compared with the state before this case, so that a change is
    // blamed on the case that made it (the whole batch is compared with
    // initial_ at the end).
    const std::string now = Snapshot(server_->db());
    EXPECT_EQ(now, before_) << what << " changed the database";
    before_ = now;
  }

  grpc::Status RunGrpc(const GrpcCase& c) {
    SCOPED_TRACE("gRPC case: " + c.name);
    const grpc::Status st = c.call();
    EXPECT_EQ(st.error_code(), c.code) << c.name << ": got " << CodeName(st.error_code()) << " '"
                                       << st.error_message() << "'";
    for (const std::string& s : c.contains) {
      const bool field = s.size() > 2 && s.compare(s.size() - 2, 2, ": ") == 0;
      EXPECT_TRUE(field ? HasLine(st.error_message(), s) : st.error_message().find(s) != std::string::npos)
          << c.name << ": the message should " << (field ? "have a line starting with '" : "contain '") << s
          << "': '" << st.error_message().substr(0, 2000) << "'";
    }
    EXPECT_LT(st.error_message().size(), kMaxMessageBytes) << c.name;
    ExpectServingAndUnchanged("gRPC case '" + c.name + "'");
    return st;
  }

  RestReply RunRest(const RestCase& c) {
    SCOPED_TRACE("REST case: " + c.name);
    const RestReply r = Rest(c.method, c.target, c.body, c.headers.empty() ? nullptr : &c.headers);
    EXPECT_EQ(r.status, c.status) << c.name << ": " << r.body.substr(0, 2000);
    EXPECT_EQ(r.content_type, "application/json") << c.name << ": " << r.body.substr(0, 200);
    const Json j = Json::parse(r.body, nullptr, /*allow_exceptions=*/false);
    const bool shaped = j.is_object() && j.contains("error") && j["error"].is_object();
    EXPECT_TRUE(shaped) << c.name << ": not the JSON error shape: " << r.body.substr(0, 2000);
    const Json e = shaped ? j["error"] : Json::object();
    EXPECT_EQ(e.value("code", ""), c.code) << c.name << ": " << r.body.substr(0, 2000);
    EXPECT_EQ(e.value("http", 0), c.status) << c.name;
    const std::string message = e.value("message", "");
    EXPECT_EQ(e.value("field", ""), c.field) << c.name << ": " << message.substr(0, 2000);
    for (const std::string& s : c.contains) {
      EXPECT_NE(message.find(s), std::string::npos)
          << c.name << ": the message should contain '" << s << "': '" << message.substr(0, 2000) << "'";
    }
    EXPECT_LT(message.size(), kMaxMessageBytes) << c.name;
    ExpectServingAndUnchanged("REST case '" + c.name + "'");
    return r;
  }

  ScratchDir dir_;
  std::unique_ptr<Vigild> server_;
  std::unique_ptr<GrpcApi> grpc_;
  std::string token_;
  std::int64_t sweep_ = 0, worker_ = 0;
  std::string initial_, before_;
};

using grpc::StatusCode;

// ------------------------------------------------------------ the tests

TEST_F(BadInputTest, GrpcRefusesEachMalformedRequestNamingTheFieldAndStoresNothing) {
  ASSERT_NO_FATAL_FAILURE(Start());
  const GrpcApi& g = *grpc_;
  const std::int64_t s = sweep_, w = worker_;
  std::vector<GrpcCase> cases;
  for (const SpecCase& sc : SpecCases()) {
    cases.push_back({"CreateSweep: " + sc.name, [&g, text = sc.text] { return g.CreateSweep(text); },
                     StatusCode::INVALID_ARGUMENT, sc.contains});
    cases.back().contains.push_back(sc.field + ": ");
  }
  auto request = [&g](const std::function<void(v1::CreateSweepRequest&)>& fill) {
    return [&g, fill] {
      v1::CreateSweepRequest req;
      fill(req);
      return g.CreateSweep(req);
    };
  };
  cases.push_back({"CreateSweep: empty spec_json", request([](auto& r) { r.set_spec_json(""); }),
                   StatusCode::INVALID_ARGUMENT, {"spec_json: ", "empty"}});
  cases.push_back({"CreateSweep: neither spec_json nor preset", request([](auto&) {}), StatusCode::INVALID_ARGUMENT,
                   {"spec: "}});
  cases.push_back({"CreateSweep: unknown preset", request([](auto& r) { r.set_preset("nope"); }),
                   StatusCode::INVALID_ARGUMENT, {"preset: ", "'nope'", "demo, paper"}});
  cases.push_back({"CreateSweep: empty preset", request([](auto& r) { r.set_preset(""); }),
                   StatusCode::INVALID_ARGUMENT, {"preset: "}});
  cases.push_back({"CreateSweep: 100 KB spec over --max-request-bytes",
                   [&g] {
                     return g.CreateSweep(With([](Json& j) { j["description"] = std::string(100 << 10, 'x'); }));
                   },
                   StatusCode::RESOURCE_EXHAUSTED, {"larger than max"}, /*in_metrics=*/false});
  // Ids.
  cases.push_back({"GetSweep: unknown id", [&g] { return g.GetSweep(kUnknownId); }, StatusCode::NOT_FOUND,
                   {"id: ", "987654"}});
  cases.push_back({"GetSweep: huge id", [&g] { return g.GetSweep(INT64_MAX); }, StatusCode::NOT_FOUND, {"id: "}});
  cases.push_back({"GetSweep: id 0", [&g] { return g.GetSweep(0); }, StatusCode::INVALID_ARGUMENT, {"id: "}});
  cases.push_back({"GetSweep: id -1", [&g] { return g.GetSweep(-1); }, StatusCode::INVALID_ARGUMENT, {"id: "}});
  cases.push_back({"CancelSweep: unknown id", [&g] { return g.CancelSweep(kUnknownId); }, StatusCode::NOT_FOUND,
                   {"id: "}});
  cases.push_back({"CancelSweep: id 0", [&g] { return g.CancelSweep(0); }, StatusCode::INVALID_ARGUMENT, {"id: "}});
  cases.push_back({"WatchSweep: unknown id", [&g] { return g.WatchSweep(kUnknownId); }, StatusCode::NOT_FOUND,
                   {"id: "}});
  cases.push_back({"WatchSweep: id -7", [&g] { return g.WatchSweep(-7); }, StatusCode::INVALID_ARGUMENT, {"id: "}});
  cases.push_back({"StreamTrialResults: unknown sweep", [&g] { return g.StreamTrialResults(kUnknownId); },
                   StatusCode::NOT_FOUND, {"sweep_id: "}});
  cases.push_back({"GetSweepResults: unknown id", [&g] { return g.Results(kUnknownId, 0); }, StatusCode::NOT_FOUND,
                   {"id: "}});
  cases.push_back({"GetSweepResults: bootstrap -1", [&g, s] { return g.Results(s, -1); },
                   StatusCode::INVALID_ARGUMENT, {"bootstrap: "}});
  cases.push_back({"GetSweepResults: bootstrap 2000000", [&g, s] { return g.Results(s, 2'000'000); },
                   StatusCode::INVALID_ARGUMENT, {"bootstrap: "}});
  cases.push_back({"ListSweeps: page_size -1", [&g] { return g.ListSweeps(-1, ""); }, StatusCode::INVALID_ARGUMENT,
                   {"page_size: "}});
  cases.push_back({"ListSweeps: page_size 5000", [&g] { return g.ListSweeps(5000, ""); },
                   StatusCode::INVALID_ARGUMENT, {"page_size: "}});
  cases.push_back({"ListSweeps: page_token garbage", [&g] { return g.ListSweeps(10, "garbage"); },
                   StatusCode::INVALID_ARGUMENT, {"page_token: "}});
  cases.push_back({"ListSweeps: page_token 12abc", [&g] { return g.ListSweeps(10, "12abc"); },
                   StatusCode::INVALID_ARGUMENT, {"page_token: "}});
  cases.push_back({"ListSweeps: page_token -3", [&g] { return g.ListSweeps(10, "-3"); },
                   StatusCode::INVALID_ARGUMENT, {"page_token: "}});
  // Trials.
  cases.push_back({"GetTrial: unknown sweep", [&g] { return g.GetTrial(kUnknownId, 0); }, StatusCode::NOT_FOUND,
                   {"sweep_id: "}});
  cases.push_back({"GetTrial: sweep 0", [&g] { return g.GetTrial(0, 0); }, StatusCode::INVALID_ARGUMENT,
                   {"sweep_id: "}});
  cases.push_back({"GetTrial: index -1", [&g, s] { return g.GetTrial(s, -1); }, StatusCode::INVALID_ARGUMENT,
                   {"index: "}});
  cases.push_back({"GetTrial: index past the end", [&g, s] { return g.GetTrial(s, 5); }, StatusCode::NOT_FOUND,
                   {"index: ", "0..0"}});
  cases.push_back({"WatchTrial: unknown sweep", [&g] { return g.WatchTrial(kUnknownId, 0); }, StatusCode::NOT_FOUND,
                   {"sweep_id: "}});
  cases.push_back({"WatchTrial: index past the end", [&g, s] { return g.WatchTrial(s, 5); }, StatusCode::NOT_FOUND,
                   {"index: "}});
  cases.push_back({"WatchTrial: index -1", [&g, s] { return g.WatchTrial(s, -1); }, StatusCode::INVALID_ARGUMENT,
                   {"index: "}});
  // Worker calls with garbage.
  cases.push_back({"RegisterWorker: threads -1", [&g] { return g.Register("w", -1); }, StatusCode::INVALID_ARGUMENT,
                   {"threads: "}});
  cases.push_back({"RegisterWorker: threads 5000", [&g] { return g.Register("w", 5000); },
                   StatusCode::INVALID_ARGUMENT, {"threads: "}});
  cases.push_back({"RegisterWorker: 300-character name", [&g] { return g.Register(std::string(300, 'w'), 1); },
                   StatusCode::INVALID_ARGUMENT, {"name"}});
  cases.push_back({"RegisterWorker: no protocol_version",
                   [&g] { return g.Register("w", 1, nullptr, nullptr, v1::WORKER_PROTOCOL_UNSPECIFIED); },
                   StatusCode::FAILED_PRECONDITION, {"protocol_version: ", "worker protocol 2 ", "sent 0"}});
  cases.push_back({"ClaimTrials: unknown worker", [&g] { return g.Claim(kUnknownId, 1); }, StatusCode::NOT_FOUND,
                   {"worker 987654"}});
  cases.push_back({"ClaimTrials: worker 0", [&g] { return g.Claim(0, 1); }, StatusCode::NOT_FOUND, {"worker 0"}});
  cases.push_back({"ClaimTrials: max_trials 0", [&g, w] { return g.Claim(w, 0); }, StatusCode::INVALID_ARGUMENT,
                   {"max_trials: "}});
  cases.push_back({"ClaimTrials: max_trials -5", [&g, w] { return g.Claim(w, -5); }, StatusCode::INVALID_ARGUMENT,
                   {"max_trials: "}});
  cases.push_back({"ClaimTrials: max_trials 20000", [&g, w] { return g.Claim(w, 20000); },
                   StatusCode::INVALID_ARGUMENT, {"max_trials: "}});
  cases.push_back({"Heartbeat: unknown worker", [&g, s] { return g.Heartbeat(kUnknownId, s, 0); },
                   StatusCode::NOT_FOUND, {"worker 987654"}});
  cases.push_back({"ReleaseTrials: unknown worker", [&g, s] { return g.Release(kUnknownId, s, 0); },
                   StatusCode::NOT_FOUND, {"worker 987654"}});
  cases.push_back({"ReleaseTrials: an unknown worker's own error",
                   [&g, s] { return g.Release(kUnknownId, s, 0, "map cumberland: out of memory"); },
                   StatusCode::NOT_FOUND, {"worker 987654"}});
  // Maps are named, never given as paths; the name field is what is wrong.
  cases.push_back({"GetMapBundle: a path", [&g] { return g.GetMapBundle("../../etc/passwd"); },
                   StatusCode::INVALID_ARGUMENT, {"name: ", "not a map name"}});
  cases.push_back({"GetMapBundle: an absolute path", [&g] { return g.GetMapBundle("/etc/passwd"); },
                   StatusCode::INVALID_ARGUMENT, {"name: "}});
  cases.push_back({"GetMapBundle: no name", [&g] { return g.GetMapBundle(""); }, StatusCode::INVALID_ARGUMENT,
                   {"name: "}});
  cases.push_back({"GetMapBundle: an unknown map", [&g] { return g.GetMapBundle("atlantis"); },
                   StatusCode::NOT_FOUND, {"name: ", "atlantis"}});
  cases.push_back({"ReportResults: unknown worker",
                   [&g, s] {
                     int stored = 0;
                     return g.Report(kUnknownId, s, 0, &stored);
                   },
                   StatusCode::NOT_FOUND, {"worker 987654"}});
  // Results and failures for trials that do not exist are acknowledged
  // (a worker must not retry them for ever) and stored nowhere.
  int stored_unknown_sweep = -1, stored_past_end = -1;
  cases.push_back({"ReportResults: a result for an unknown sweep",
                   [&g, w, &stored_unknown_sweep] { return g.Report(w, kUnknownId, 0, &stored_unknown_sweep); },
                   StatusCode::OK, {}});
  cases.push_back({"ReportResults: a result past the sweep's last trial",
                   [&g, w, s, &stored_past_end] { return g.Report(w, s, 5, &stored_past_end); }, StatusCode::OK, {}});
  cases.push_back({"ReportResults: a failure of an unknown trial", [&g, w] { return g.ReportFailure(w, kUnknownId, 3); },
                   StatusCode::OK, {}});

  const std::int64_t rejected_grpc = Rejected("grpc"), rejected_rest = Rejected("rest");
  std::map<std::string, std::int64_t> refusals = Refusals("grpc");
  int refused = 0;
  for (const GrpcCase& c : cases) {
    RunGrpc(c);
    if (c.code != StatusCode::OK && c.in_metrics) {
      ++refused;
      ++refusals[CodeName(c.code)];
    }
  }
  EXPECT_EQ(Refusals("grpc"), refusals) << "refused gRPC calls by code";
  EXPECT_EQ(stored_unknown_sweep, 0);
  EXPECT_EQ(stored_past_end, 0);
  EXPECT_GE(cases.size(), 40u);
  EXPECT_EQ(Snapshot(server_->db()), initial_) << "the batch changed the database";
  EXPECT_EQ(Rejected("grpc") - rejected_grpc, refused) << "every refused gRPC call counts once";
  EXPECT_EQ(Rejected("rest"), rejected_rest) << "no REST call was refused";
  EXPECT_TRUE(server_->running());
}

TEST_F(BadInputTest, RestRefusesEachMalformedRequestNamingTheFieldAndStoresNothing) {
  ASSERT_NO_FATAL_FAILURE(Start());
  const std::string sweep = "/api/v1/sweeps/" + std::to_string(sweep_);
  const std::string bad = "INVALID_ARGUMENT", missing = "NOT_FOUND";
  std::vector<RestCase> cases;
  for (const SpecCase& sc : SpecCases()) {
    cases.push_back({"POST spec: " + sc.name, "POST", "/api/v1/sweeps", sc.text, 400, bad, sc.field, sc.contains});
  }
  const std::string good = BaseSpec().dump();
  cases.push_back({"POST an empty body", "POST", "/api/v1/sweeps", "", 400, bad, "body", {"empty"}});
  cases.push_back({"POST ?preset=nope", "POST", "/api/v1/sweeps?preset=nope", "", 400, bad, "preset", {"'nope'"}});
  cases.push_back({"POST both ?preset= and a body", "POST", "/api/v1/sweeps?preset=demo", good, 400, bad, "preset",
                   {"not both"}});
  cases.push_back({"POST ?record_telemetry=maybe", "POST", "/api/v1/sweeps?record_telemetry=maybe", good, 400, bad,
                   "record_telemetry", {"'maybe'"}});
  cases.push_back({"POST a 100 KB body over --max-request-bytes", "POST", "/api/v1/sweeps",
                   With([](Json& j) { j["description"] = std::string(100 << 10, 'x'); }), 413, "RESOURCE_EXHAUSTED",
                   "body", {"65536"}});
  // Ids in the path.
  cases.push_back({"GET sweep id abc", "GET", "/api/v1/sweeps/abc", "", 400, bad, "id", {"'abc'"}});
  cases.push_back({"GET sweep id 0", "GET", "/api/v1/sweeps/0", "", 400, bad, "id", {"'0'"}});
  cases.push_back({"GET sweep id -5", "GET", "/api/v1/sweeps/-5", "", 400, bad, "id", {"'-5'"}});
  cases.push_back({"GET sweep id 1.5", "GET", "/api/v1/sweeps/1.5", "", 400, bad, "id", {"'1.5'"}});
  cases.push_back({"GET sweep id 99999999999999999999 (over int64)", "GET", "/api/v1/sweeps/99999999999999999999", "",
                   400, bad, "id", {"'99999999999999999999'"}});
  cases.push_back({"GET sweep id with invalid UTF-8", "GET", "/api/v1/sweeps/%FF%FE", "", 400, bad, "id", {}});
  cases.push_back({"GET sweep id ..%2F..%2Fetc%2Fpasswd (decoded: no such route)", "GET",
                   "/api/v1/sweeps/..%2F..%2Fetc%2Fpasswd", "", 404, missing, "path", {}});
  cases.push_back({"GET unknown sweep", "GET", "/api/v1/sweeps/987654", "", 404, missing, "id", {"987654"}});
  cases.push_back({"GET sweep id 9223372036854775807 (unknown)", "GET", "/api/v1/sweeps/9223372036854775807", "",
                   404, missing, "id", {}});
  cases.push_back({"cancel sweep id abc", "POST", "/api/v1/sweeps/abc:cancel", "", 400, bad, "id", {"'abc'"}});
  cases.push_back({"cancel sweep id 0", "POST", "/api/v1/sweeps/0:cancel", "", 400, bad, "id", {}});
  cases.push_back({"cancel unknown sweep", "POST", "/api/v1/sweeps/987654:cancel", "", 404, missing, "id", {"987654"}});
  cases.push_back({"results of unknown sweep", "GET", "/api/v1/sweeps/987654/results", "", 404, missing, "id", {}});
  cases.push_back({"results.csv of unknown sweep", "GET", "/api/v1/sweeps/987654/results.csv", "", 404, missing, "id",
                   {"987654"}});
  cases.push_back({"results.csv of sweep id x", "GET", "/api/v1/sweeps/x/results.csv", "", 400, bad, "id", {}});
  cases.push_back({"events of unknown sweep", "GET", "/api/v1/sweeps/987654/events", "", 404, missing, "id",
                   {"987654"}});
  cases.push_back({"events of sweep id -1", "GET", "/api/v1/sweeps/-1/events", "", 400, bad, "id", {}});
  cases.push_back({"trial index abc", "GET", sweep + "/trials/abc", "", 400, bad, "index", {"'abc'"}});
  cases.push_back({"trial index -1", "GET", sweep + "/trials/-1", "", 400, bad, "index", {}});
  cases.push_back({"trial index past the end", "GET", sweep + "/trials/5", "", 404, missing, "index", {"0..0"}});
  cases.push_back({"trial of unknown sweep", "GET", "/api/v1/sweeps/987654/trials/0", "", 404, missing, "id",
                   {"987654"}});
  cases.push_back({"telemetry of trial past the end", "GET", sweep + "/trials/5/telemetry", "", 404, missing, "index",
                   {"0..0"}});
  cases.push_back({"telemetry of unknown sweep", "GET", "/api/v1/sweeps/987654/trials/0/telemetry", "", 404, missing,
                   "id", {"987654"}});
  cases.push_back({"telemetry of trial index x", "GET", sweep + "/trials/x/telemetry", "", 400, bad, "index", {}});
  // Query parameters.
  cases.push_back({"results ?bootstrap=-1", "GET", sweep + "/results?bootstrap=-1", "", 400, bad, "bootstrap",
                   {"'-1'"}});
  cases.push_back({"results ?bootstrap=abc", "GET", sweep + "/results?bootstrap=abc", "", 400, bad, "bootstrap",
                   {"'abc'"}});
  cases.push_back({"results ?bootstrap=2000000", "GET", sweep + "/results?bootstrap=2000000", "", 400, bad,
                   "bootstrap", {}});
  cases.push_back({"results ?bootstrap= (empty)", "GET", sweep + "/results?bootstrap=", "", 400, bad, "bootstrap",
                   {}});
  cases.push_back({"results ?seed=x", "GET", sweep + "/results?seed=x", "", 400, bad, "seed", {"'x'"}});
  cases.push_back({"configurations ?unit=repeat", "GET", sweep + "/configurations?unit=repeat", "", 400, bad, "unit",
                   {"'repeat'"}});
  cases.push_back({"configurations ?aggregate=mean without unit=configuration", "GET",
                   sweep + "/configurations?aggregate=mean", "", 400, bad, "aggregate", {}});
  cases.push_back({"results ?unit=repeat", "GET", sweep + "/results?unit=repeat", "", 400, bad, "unit", {"'repeat'"}});
  cases.push_back({"results ?unit=configuration&aggregate=max", "GET",
                   sweep + "/results?unit=configuration&aggregate=max", "", 400, bad, "aggregate", {"'max'"}});
  cases.push_back({"results ?aggregate=mean without unit=configuration", "GET", sweep + "/results?aggregate=mean", "",
                   400, bad, "aggregate", {"unit configuration"}});
  cases.push_back({"results ?seed=-1", "GET", sweep + "/results?seed=-1", "", 400, bad, "seed", {"'-1'"}});
  cases.push_back({"results ?seed=%FF (invalid UTF-8)", "GET", sweep + "/results?seed=%FF", "", 400, bad, "seed", {}});
  cases.push_back({"list ?page_size=0", "GET", "/api/v1/sweeps?page_size=0", "", 400, bad, "page_size", {"'0'"}});
  cases.push_back({"list ?page_size=abc", "GET", "/api/v1/sweeps?page_size=abc", "", 400, bad, "page_size", {}});
  cases.push_back({"list ?page_size=1001", "GET", "/api/v1/sweeps?page_size=1001", "", 400, bad, "page_size", {}});
  cases.push_back({"list ?page_token=garbage", "GET", "/api/v1/sweeps?page_token=garbage", "", 400, bad, "page_token",
                   {}});
  // Routes.
  cases.push_back({"unknown route", "GET", "/api/v1/nope", "", 404, missing, "path", {"/api/v1/nope"}});
  cases.push_back({"unknown version", "GET", "/api/v2/sweeps", "", 404, missing, "path", {}});
  // "/" is the web page (web_api_test.cc); a file that is not in it is a
  // JSON 404 like any unknown route.
  cases.push_back({"a file the page lacks", "GET", "/no-such-page.html", "", 404, missing, "path", {"/no-such-page.html"}});
  cases.push_back({"DELETE a sweep (no such route)", "DELETE", sweep, "", 404, missing, "path", {"DELETE"}});
  cases.push_back({"PUT a sweep (no such route)", "PUT", sweep, good, 404, missing, "path", {"PUT"}});
  cases.push_back({"GET on :cancel", "GET", sweep + ":cancel", "", 404, missing, "path", {}});
  cases.push_back({"POST /api/v1/maps", "POST", "/api/v1/maps", "{}", 404, missing, "path", {}});
  cases.push_back({"an empty sweep id", "GET", "/api/v1/sweeps/", "", 404, missing, "path", {}});
  // Malformed HTTP, as bytes.
  cases.push_back({"a request line that is not HTTP", "RAW", "", "HELLO\r\n\r\n", 400, bad, "request", {}});
  cases.push_back({"Content-Length not a number", "RAW", "",
                   "POST /api/v1/sweeps HTTP/1.1\r\nHost: x\r\nContent-Length: lots\r\n\r\n{}", 400, bad,
                   "Content-Length", {"'lots'"}});
  cases.push_back({"Content-Length -5", "RAW", "",
                   "POST /api/v1/sweeps HTTP/1.1\r\nHost: x\r\nContent-Length: -5\r\n\r\n{}", 400, bad,
                   "Content-Length", {"'-5'"}});
  cases.push_back({"Content-Length 99999999999999999999999 (over 64 bits)", "RAW", "",
                   "POST /api/v1/sweeps HTTP/1.1\r\nHost: x\r\nContent-Length: 99999999999999999999999\r\n\r\n{}",
                   400, bad, "Content-Length", {}});

  const std::int64_t rejected_grpc = Rejected("grpc"), rejected_rest = Rejected("rest");
  for (const RestCase& c : cases) RunRest(c);
  EXPECT_GE(cases.size(), 40u);
  EXPECT_EQ(Snapshot(server_->db()), initial_) << "the batch changed the database";
  EXPECT_EQ(Rejected("rest") - rejected_rest, static_cast<std::int64_t>(cases.size()))
      << "every refused REST request counts once";
  // The REST API calls the services in-process: nothing counted twice.
  EXPECT_EQ(Rejected("grpc") - rejected_grpc, 0);
  EXPECT_TRUE(server_->running());
}

// A worker that reports a poisoned result: no outcome
// (a CSV line instead, even the genuine one), a value that is not a
// number, an outcome no trial can have, values that disagree with each
// other, a node the map lacks, another copy of the map. Each is refused
// before it is stored (the trial stays leased, so it can run again), the
// sweep's results and export keep working, and the genuine outcome — read
// from the line `vigil sweep run` of the same spec writes — is then stored
// as exactly that line.
TEST_F(BadInputTest, PoisonedResultsAreRefusedAndTheSweepStaysReadable) {
  ASSERT_NO_FATAL_FAILURE(Start());
  const std::string csv = dir_.str() + "/local.csv";
  {
    std::ofstream(dir_.str() + "/spec.json") << BaseSpec().dump();
    const auto again = test_util::RunCommand(std::string(VIGIL_CLI_PATH) + " sweep run " + dir_.str() +
                                             "/spec.json --out " + csv + " --quiet --map-path " + kMaps);
    ASSERT_EQ(again.exit_code, 0) << again.out;
  }
  std::vector<std::string> lines;
  {
    std::ifstream in(csv);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_EQ(lines.size(), 2u) << "header and one trial";
  const std::string genuine = lines[1];
  // The table's lines here have no quoted fields (source "open").
  auto split = [](const std::string& l) {
    std::vector<std::string> out(1);
    for (char c : l) {
      if (c == ',') out.emplace_back();
      else out.back().push_back(c);
    }
    return out;
  };
  ASSERT_EQ(genuine.find('"'), std::string::npos) << genuine;
  const std::vector<std::string> cols = split(lines[0]), fields = split(genuine);
  auto field = [&](const std::string& c) { return fields[std::find(cols.begin(), cols.end(), c) - cols.begin()]; };
  auto with = [&](const std::string& c, const std::string& v) {
    std::vector<std::string> f = fields;
    f[std::find(cols.begin(), cols.end(), c) - cols.begin()] = v;
    std::string l;
    for (const std::string& x : f) l += (l.empty() ? "" : ",") + x;
    return l;
  };

  int leased = 0;
  ASSERT_TRUE(grpc_->Claim(worker_, 1, &leased).ok());
  ASSERT_EQ(leased, 1);
  // The outcome as the line has it: what a genuine worker reports.
  v1::TrialOutcomeValues outcome;
  outcome.set_idleness(std::stod(field("idleness")));
  outcome.set_max_idleness(std::stod(field("max_idleness")));
  outcome.set_onset(std::stoi(field("onset")));
  outcome.set_found(field("found") == "true");
  outcome.set_found_step(field("found_step").empty() ? -1 : std::stoi(field("found_step")));
  outcome.set_ttf(std::stoi(field("ttf")));
  outcome.set_found_by(field("found_by"));
  outcome.set_search_steps(std::stoi(field("search_steps")));
  outcome.set_visit_idleness(std::stod(field("visit_idleness")));
  outcome.set_visit_idleness_worst(std::stod(field("visit_idleness_worst")));
  outcome.set_visit_idleness_sd(std::stod(field("visit_idleness_sd")));
  outcome.set_visit_idleness_max(std::stod(field("visit_idleness_max")));
  if (!field("interference").empty()) outcome.set_interference(std::stoll(field("interference")));
  outcome.set_role_switches(std::stoi(field("role_switches")));
  for (const char* c : {"robot_role_switches", "robot_search_steps"}) {
    const std::string& list = field(c);
    auto* values = std::string_view(c) == "robot_search_steps" ? outcome.mutable_robot_search_steps()
                                                               : outcome.mutable_robot_role_switches();
    for (std::size_t at = 0, semi = 0; at <= list.size(); at = semi + 1) {
      semi = std::min(list.find(';', at), list.size());
      values->Add(std::stoi(list.substr(at, semi - at)));
    }
  }
  for (std::size_t at = 0, semi = 0; at <= field("node_idleness").size(); at = semi + 1) {
    const std::string& nodes = field("node_idleness");
    semi = std::min(nodes.find(';', at), nodes.size());
    outcome.add_node_idleness(std::stod(nodes.substr(at, semi - at)));
  }
  const std::string sha = field("map_sha256");
  // As a genuine worker sets the fields; `spoil` changes what it says.
  auto report = [&](const std::function<void(v1::TrialResult&)>& spoil) {
    v1::ReportResultsRequest req;
    req.set_worker_id(worker_);
    v1::TrialResult* r = req.add_results();
    r->set_sweep_id(sweep_);
    r->set_index(0);
    r->set_map_sha256(sha);
    *r->mutable_outcome() = outcome;
    spoil(*r);
    auto ctx = grpc_->Ctx();
    v1::ReportResultsResponse resp;
    const grpc::Status st = grpc_->workers->ReportResults(ctx.get(), req, &resp);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return resp.stored() + resp.duplicates();
  };
  auto readable = [&] {
    v1::GetSweepResultsRequest req;
    req.set_id(sweep_);
    req.set_bootstrap(100);
    auto ctx = grpc_->Ctx();
    v1::GetSweepResultsResponse resp;
    const grpc::Status st = grpc_->sweeps->GetSweepResults(ctx.get(), req, &resp);
    const RestReply csv_reply = Rest("GET", "/api/v1/sweeps/" + std::to_string(sweep_) + "/results.csv");
    return st.ok() && csv_reply.status == 200 ? csv_reply.body : "unreadable: " + st.error_message();
  };
  struct Case {
    std::string what;
    std::function<void(v1::TrialResult&)> spoil;
  };
  const std::vector<Case> cases = {
      {"no outcome, the genuine line instead",
       [&](v1::TrialResult& r) {
         r.clear_outcome();
         r.set_csv_line(genuine);
         r.set_map(field("map"));
         r.set_seed(std::stoull(field("seed")));
       }},
      {"a second row injected into found_by",
       [&](v1::TrialResult& r) { r.mutable_outcome()->set_found_by("searcher\n" + with("idleness", "0.5")); }},
      {"an idleness that is not a number", [](v1::TrialResult& r) { r.mutable_outcome()->set_idleness(std::nan("")); }},
      {"an idleness below zero", [](v1::TrialResult& r) { r.mutable_outcome()->set_idleness(-3); }},
      {"a ttf past the trial's steps", [](v1::TrialResult& r) { r.mutable_outcome()->set_ttf(999999); }},
      {"a ttf that disagrees with the onset",
       [](v1::TrialResult& r) { r.mutable_outcome()->set_ttf(r.outcome().ttf() + 1); }},
      {"a node the map lacks", [](v1::TrialResult& r) { r.mutable_outcome()->add_node_idleness(1); }},
      {"a role switch of a static trial", [](v1::TrialResult& r) {
         r.mutable_outcome()->set_role_switches(1);
         r.mutable_outcome()->set_robot_role_switches(0, 1);
       }},
      {"a robot the team lacks", [](v1::TrialResult& r) { r.mutable_outcome()->add_robot_search_steps(0); }},
      {"another copy of the map", [](v1::TrialResult& r) { r.set_map_sha256(std::string(64, 'b')); }},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(report(c.spoil), 0) << c.what << ": stored";
    v1::GetTrialResponse t;
    auto ctx = grpc_->Ctx();
    v1::GetTrialRequest req;
    req.set_sweep_id(sweep_);
    req.set_index(0);
    ASSERT_TRUE(grpc_->trials->GetTrial(ctx.get(), req, &t).ok());
    EXPECT_EQ(t.state(), v1::TRIAL_STATE_LEASED) << c.what << ": the trial is no longer waiting for its result";
    EXPECT_EQ(readable().rfind("unreadable", 0), std::string::npos) << c.what << ": " << readable();
  }
  EXPECT_NE(server_->Log().find("not stored"), std::string::npos) << "refusals are logged";
  // The genuine outcome is stored as the genuine line, and it is what the
  // export gives back.
  EXPECT_EQ(report([](v1::TrialResult&) {}), 1);
  const std::string exported = readable();
  EXPECT_NE(exported.find(genuine + "\n"), std::string::npos) << exported;
  EXPECT_TRUE(server_->running());
}

TEST_F(BadInputTest, MissingOrWrongTokenIsUnauthenticatedAndSaysNothingMore) {
  const std::string token = "bad-input-suite-token-0123456789";
  const std::string token_file = dir_.Write("token", token + "\n");
  ASSERT_NO_FATAL_FAILURE(Start({"--token-file", token_file}, token));
  const GrpcApi& g = *grpc_;
  const std::int64_t s = sweep_, w = worker_;
  const std::string none, wrong = "Bearer not-the-token", bare = token, lower = "bearer " + token,
                          longer = "Bearer " + token + "x", basic = "Basic " + token;
  const std::string spec = BaseSpec().dump(), bad_spec = WithMap("../x");
  std::vector<GrpcCase> grpc_cases;
  auto create = [&g](const std::string& text, const std::string& auth) {
    return [&g, text, auth] {
      v1::CreateSweepRequest req;
      req.set_spec_json(text);
      return g.CreateSweep(req, nullptr, &auth);
    };
  };
  const auto unauth = StatusCode::UNAUTHENTICATED;
  grpc_cases.push_back({"CreateSweep without a token", create(spec, none), unauth, {}});
  grpc_cases.push_back({"CreateSweep with a wrong token", create(spec, wrong), unauth, {}});
  grpc_cases.push_back({"CreateSweep of a bad spec without a token (no validation detail)", create(bad_spec, none),
                        unauth, {}});
  grpc_cases.push_back({"CreateSweep with the token but no 'Bearer '", create(spec, bare), unauth, {}});
  grpc_cases.push_back({"CreateSweep with the token and one more character", create(spec, longer), unauth, {}});
  grpc_cases.push_back({"GetSweep without a token", [&g, s, &none] { return g.GetSweep(s, nullptr, &none); }, unauth,
                        {}});
  grpc_cases.push_back({"GetSweep of an unknown id with a wrong token (no NOT_FOUND)",
                        [&g, &wrong] { return g.GetSweep(kUnknownId, nullptr, &wrong); }, unauth, {}});
  grpc_cases.push_back({"ListSweeps with 'Basic'", [&g, &basic] { return g.ListSweeps(10, "", &basic); }, unauth, {}});
  grpc_cases.push_back({"GetTrial with lower-case 'bearer'", [&g, s, &lower] { return g.GetTrial(s, 0, &lower); },
                        unauth, {}});
  grpc_cases.push_back({"ListMaps without a token", [&g, &none] { return g.ListMaps(&none); }, unauth, {}});
  grpc_cases.push_back({"RegisterWorker without a token", [&g, &none] { return g.Register("intruder", 1, nullptr, &none); },
                        unauth, {}});
  grpc_cases.push_back({"ClaimTrials with a wrong token", [&g, w, &wrong] { return g.Claim(w, 5, nullptr, &wrong); },
                        unauth, {}});

  const httplib::Headers no_headers = {{"X-Nothing", "1"}};
  auto with = [](const std::string& v) { return httplib::Headers{{"Authorization", v}}; };
  std::vector<RestCase> rest_cases = {
      {"GET sweeps without a token", "GET", "/api/v1/sweeps", "", 401, "UNAUTHENTICATED", "", {}, no_headers},
      {"GET sweeps with a wrong token", "GET", "/api/v1/sweeps", "", 401, "UNAUTHENTICATED", "", {}, with(wrong)},
      {"GET sweeps with 'Basic'", "GET", "/api/v1/sweeps", "", 401, "UNAUTHENTICATED", "", {}, with(basic)},
      {"GET sweeps with the bare token", "GET", "/api/v1/sweeps", "", 401, "UNAUTHENTICATED", "", {}, with(bare)},
      {"GET sweeps with the token and one more character", "GET", "/api/v1/sweeps", "", 401, "UNAUTHENTICATED", "", {},
       with(longer)},
      {"GET sweeps with the token in the query", "GET", "/api/v1/sweeps?access_token=" + token, "", 401,
       "UNAUTHENTICATED", "", {}, no_headers},
      {"POST a valid spec without a token", "POST", "/api/v1/sweeps", spec, 401, "UNAUTHENTICATED", "", {},
       no_headers},
      {"POST a bad spec with a wrong token (no validation detail)", "POST", "/api/v1/sweeps", bad_spec, 401,
       "UNAUTHENTICATED", "", {}, with(wrong)},
      {"GET an unknown sweep without a token (no NOT_FOUND)", "GET", "/api/v1/sweeps/987654", "", 401,
       "UNAUTHENTICATED", "", {}, no_headers},
      {"GET a bad sweep id without a token (no validation detail)", "GET", "/api/v1/sweeps/abc", "", 401,
       "UNAUTHENTICATED", "", {}, no_headers},
      {"cancel without a token", "POST", "/api/v1/sweeps/1:cancel", "", 401, "UNAUTHENTICATED", "", {}, no_headers},
      {"GET /metrics without a token", "GET", "/metrics", "", 401, "UNAUTHENTICATED", "", {}, no_headers},
      {"GET maps with a wrong token", "GET", "/api/v1/maps", "", 401, "UNAUTHENTICATED", "", {}, with(wrong)},
      {"GET results with lower-case 'bearer'", "GET", "/api/v1/sweeps/1/results?bootstrap=-1", "", 401,
       "UNAUTHENTICATED", "", {}, with(lower)},
  };

  const std::int64_t rejected_grpc = Rejected("grpc"), rejected_rest = Rejected("rest");
  for (const GrpcCase& c : grpc_cases) {
    const grpc::Status st = RunGrpc(c);
    EXPECT_EQ(st.error_message(), "unauthenticated") << c.name << ": the refusal says no more";
  }
  for (const RestCase& c : rest_cases) {
    const RestReply r = RunRest(c);
    EXPECT_EQ(r.www_authenticate, "Bearer") << c.name;
    EXPECT_EQ(Json::parse(r.body, nullptr, false)["error"].value("message", ""), "unauthenticated") << c.name;
    EXPECT_EQ(r.body.find(token), std::string::npos) << c.name;
  }
  EXPECT_GE(grpc_cases.size() + rest_cases.size(), 20u);
  EXPECT_EQ(Snapshot(server_->db()), initial_) << "the batch changed the database";
  EXPECT_EQ(Rejected("grpc") - rejected_grpc, static_cast<std::int64_t>(grpc_cases.size()));
  EXPECT_EQ(Rejected("rest") - rejected_rest, static_cast<std::int64_t>(rest_cases.size()));
  // /healthz needs no token and says only whether the server is serving.
  const httplib::Headers nothing = no_headers;
  const RestReply h = Rest("GET", "/healthz", "", &nothing);
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(Json::parse(h.body, nullptr, false), Json({{"status", "SERVING"}, {"database", "ok"}}));
}

}  // namespace
}  // namespace vigil
