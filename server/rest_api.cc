#include "server/rest_api.h"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <nlohmann/json.hpp>

#include "core/trial_table.h"
#include "proto/api_json.h"
#include "proto/rpc_credentials.h"

namespace vigil::server {
namespace {

using httplib::Request;
using httplib::Response;
using Json = nlohmann::json;

constexpr const char* kJson = "application/json";


// The gRPC code a finished HTTP response stands for (for the metrics).
grpc::StatusCode CodeOfHttp(int status) {
  if (status < 400) return grpc::StatusCode::OK;
  switch (status) {
    case 400: return grpc::StatusCode::INVALID_ARGUMENT;
    case 401: return grpc::StatusCode::UNAUTHENTICATED;
    case 403: return grpc::StatusCode::PERMISSION_DENIED;
    case 404: return grpc::StatusCode::NOT_FOUND;
    case 405: return grpc::StatusCode::UNIMPLEMENTED;
    case 409: return grpc::StatusCode::FAILED_PRECONDITION;
    case 413: return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case 429: return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case 501: return grpc::StatusCode::UNIMPLEMENTED;
    case 503: return grpc::StatusCode::UNAVAILABLE;
    case 504: return grpc::StatusCode::DEADLINE_EXCEEDED;
    default: return grpc::StatusCode::INTERNAL;
  }
}

// JSON text of `j`. Messages may echo what a client sent (a path segment,
// a query value) and so hold bytes that are not UTF-8: those become U+FFFD
// instead of an exception (which would turn a 400 into a 500).
std::string Dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

void SendError(Response& res, grpc::StatusCode code, const std::string& message, int http = 0) {
  res.status = http ? http : HttpStatusOf(code);
  Json e = {{"code", StatusCodeName(code)}, {"http", res.status}, {"message", message}};
  if (const std::string f = FieldOf(message); !f.empty()) e["field"] = f;
  res.set_content(Dump(Json{{"error", e}}), kJson);
}

void SendError(Response& res, const grpc::Status& st) { SendError(res, st.error_code(), st.error_message()); }

void SendJson(Response& res, const Json& j, int status = 200) {
  res.status = status;
  res.set_content(Dump(j), kJson);
}

// A store error about sweep `id` (named "id" in the path).
void SendSweepError(Response& res, std::int64_t id, const Status& s) {
  if (s.code() == Status::Code::kNotFound) {
    return SendError(res, grpc::StatusCode::NOT_FOUND, "id: no sweep " + std::to_string(id));
  }
  SendError(res, ToGrpc(s));
}

// A path id or query number, or a 400 naming `field`.
bool ParseInt(const std::string& text, const char* field, std::int64_t lo, std::int64_t hi, std::int64_t& out,
              Response& res) {
  std::int64_t v = 0;
  const char* end = text.data() + text.size();
  auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end || v < lo || v > hi) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
              std::string(field) + ": '" + text.substr(0, 40) + "' is not an integer in " + std::to_string(lo) +
                  ".." + std::to_string(hi));
    return false;
  }
  out = v;
  return true;
}

bool ParseUint(const std::string& text, const char* field, std::uint64_t& out, Response& res) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
              std::string(field) + ": '" + text.substr(0, 40) + "' is not an unsigned 64-bit integer");
    return false;
  }
  out = v;
  return true;
}

bool ParseBool(const std::string& text, const char* field, bool& out, Response& res) {
  if (text == "true" || text == "1") {
    out = true;
  } else if (text == "false" || text == "0") {
    out = false;
  } else {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
              std::string(field) + ": '" + text.substr(0, 40) + "' is not true or false");
    return false;
  }
  return true;
}

constexpr std::int64_t kMaxId = INT64_MAX;

// One Server-Sent Event.
std::string Event(const char* name, const Json& data) {
  return std::string("event: ") + name + "\ndata: " + Dump(data) + "\n\n";
}

// Answers with a Server-Sent Events stream: `follow` sends each event
// through `send` (false once the client has gone) and returns how the
// stream ended; an error ends it with an "error" event.
void StreamEvents(Response& res,
                  std::function<grpc::Status(const std::function<bool(const std::string&)>& send)> follow) {
  res.set_header("Cache-Control", "no-cache");
  res.set_chunked_content_provider("text/event-stream",
                                   [follow = std::move(follow)](std::size_t, httplib::DataSink& sink) {
                                     auto send = [&](const std::string& e) { return sink.write(e.data(), e.size()); };
                                     const grpc::Status st = follow(send);
                                     if (!st.ok()) {
                                       send(Event("error", {{"code", StatusCodeName(st.error_code())},
                                                            {"message", st.error_message()}}));
                                     }
                                     sink.done();
                                     return true;
                                   });
}

}  // namespace

int HttpStatusOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return 200;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE: return 400;
    case grpc::StatusCode::UNAUTHENTICATED: return 401;
    case grpc::StatusCode::PERMISSION_DENIED: return 403;
    case grpc::StatusCode::NOT_FOUND: return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::ABORTED: return 409;
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return 429;
    case grpc::StatusCode::UNIMPLEMENTED: return 501;
    case grpc::StatusCode::UNAVAILABLE: return 503;
    case grpc::StatusCode::DEADLINE_EXCEEDED: return 504;
    default: return 500;
  }
}

std::string FieldOf(const std::string& message) {
  const std::string first = message.substr(0, message.find('\n'));
  const auto colon = first.find(": ");
  if (colon == std::string::npos || colon == 0) return "";
  const std::string f = first.substr(0, colon);
  return f.find(' ') == std::string::npos ? f : "";
}

RestApi::RestApi(ServerState& state, SweepServiceImpl& sweeps, TrialServiceImpl& trials, MapServiceImpl& maps)
    : s_(state), sweeps_(sweeps), trials_(trials), maps_(maps) {
  const ServerOptions& o = state.options();
  // With TLS configured for gRPC, HTTPS with the same certificate.
  if (!o.tls_cert.empty()) {
    http_ = std::make_unique<httplib::SSLServer>(o.tls_cert.c_str(), o.tls_key.c_str());
  } else {
    http_ = std::make_unique<httplib::Server>();
  }
  Routes();
}

RestApi::~RestApi() { Stop(); }

Result<int> RestApi::Start(const std::string& listen) {
  if (!http_->is_valid()) return Status::InvalidArgument("--tls-cert/--tls-key: not a usable certificate and key");
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos) return Status::InvalidArgument("--http-listen: '" + listen + "' is not HOST:PORT");
  const std::string host = listen.substr(0, colon);
  int port = 0;
  const std::string port_text = listen.substr(colon + 1);
  auto r = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port_text.empty() || r.ec != std::errc() || r.ptr != port_text.data() + port_text.size() || port < 0 ||
      port > 65535) {
    return Status::InvalidArgument("--http-listen: port '" + port_text + "' is not 0..65535");
  }
  if (port == 0) {
    port = http_->bind_to_any_port(host);
    if (port <= 0) return Status::IoError("--http-listen: cannot bind " + listen);
  } else if (!http_->bind_to_port(host, port)) {
    return Status::IoError("--http-listen: cannot bind " + listen);
  }
  thread_ = std::thread([this] { http_->listen_after_bind(); });
  return port;
}

void RestApi::Stop() {
  if (http_) http_->stop();
  if (thread_.joinable()) thread_.join();
}

void RestApi::Routes() {
  httplib::Server& h = *http_;
  // Pollers keep connections alive; each holds a thread while it does.
  // 256 threads: a poller per lab member's script and a live stream per
  // open browser tab, with room to spare; a thread is mostly an idle stack.
  h.new_task_queue = [] { return new httplib::ThreadPool(256); };
  h.set_payload_max_length(static_cast<std::size_t>(s_.options().max_request_bytes));
  // A kept-alive connection holds its thread, so it is closed after 100
  // requests: a client beyond the pool's size then waits for one turn, not
  // for ever (the client reconnects at once).
  h.set_keep_alive_max_count(100);
  // Responses go out as two writes (headers, body); without TCP_NODELAY,
  // Nagle and the client's delayed ACK hold the body back ~40 ms per call.
  h.set_tcp_nodelay(true);
  h.set_read_timeout(30, 0);
  h.set_logger([this](const Request&, const Response& res) { s_.metrics().CountCall(Api::kRest, CodeOfHttp(res.status)); });
  // Responses httplib makes itself (no route, a body over the limit, a
  // malformed request) get the same error shape as ours.
  h.set_error_handler([this](const Request& req, Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 413) {
      SendError(res, grpc::StatusCode::RESOURCE_EXHAUSTED,
                "body: larger than the limit of " + std::to_string(s_.options().max_request_bytes) +
                    " bytes (--max-request-bytes)",
                413);
    } else if (res.status == 404) {
      SendError(res, grpc::StatusCode::NOT_FOUND, "path: no route " + req.method + " " + req.path.substr(0, 200), 404);
    } else if (res.status >= 500) {
      SendError(res, grpc::StatusCode::INTERNAL, "internal error (HTTP " + std::to_string(res.status) + ")",
                res.status);
    } else {
      SendError(res, grpc::StatusCode::INVALID_ARGUMENT, "request: malformed (HTTP " + std::to_string(res.status) + ")",
                res.status);
    }
  });

  // A Content-Length that is not a byte count is refused as soon as the
  // headers are in: httplib would take "lots" for 0 and "-5" for 2^64 - 5
  // (and wait for that much). Whatever was sent after the headers is then
  // read as the next request, and refused as malformed. A body declared
  // over the limit is left to httplib, which reads and discards it before
  // its 413: refusing it unread would leave a client that is still sending
  // with a broken pipe instead of the answer.
  h.set_pre_routing_handler([](const Request& req, Response& res) {
    if (!req.has_header("Content-Length")) return httplib::Server::HandlerResponse::Unhandled;
    const std::string text = req.get_header_value("Content-Length");
    std::uint64_t length = 0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), length);
    if (!text.empty() && r.ec == std::errc() && r.ptr == text.data() + text.size()) {
      return httplib::Server::HandlerResponse::Unhandled;
    }
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
              "Content-Length: '" + text.substr(0, 40) + "' is not a byte count", 400);
    return httplib::Server::HandlerResponse::Handled;
  });

  // A route that throws is the server's fault: a 500 in the same shape.
  h.set_exception_handler([](const Request& req, Response& res, std::exception_ptr ep) {
    std::string what = "unknown exception";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    spdlog::error("REST {} {}: {}", req.method, req.path.substr(0, 200), what);
    SendError(res, grpc::StatusCode::INTERNAL, "internal error", 500);
  });

  // Every route but /healthz needs the token when one is configured.
  auto guard = [this](std::function<void(const Request&, Response&)> route) {
    return [this, route = std::move(route)](const Request& req, Response& res) {
      const std::string& token = s_.options().token;
      if (!token.empty() && !BearerMatches(req.get_header_value("Authorization"), token)) {
        res.set_header("WWW-Authenticate", "Bearer");
        SendError(res, grpc::StatusCode::UNAUTHENTICATED, "unauthenticated");
        return;
      }
      route(req, res);
    };
  };

  h.Get("/healthz", [](const Request&, Response& res) { SendJson(res, {{"status", "SERVING"}}); });

  h.Get("/metrics", guard([this](const Request&, Response& res) {
          const std::int64_t now = ServerState::NowMs();
          auto totals = s_.store().CountTotals(now - s_.options().lease_ms);
          if (!totals.ok()) {
            SendError(res, ToGrpc(totals.status()));
            return;
          }
          res.set_content(s_.metrics().Render(totals.value(), s_.store().Stats(), now),
                          "text/plain; version=0.0.4; charset=utf-8");
        }));

  h.Get("/api/v1/maps", guard([this](const Request&, Response& res) {
          v1::ListMapsRequest req;
          v1::ListMapsResponse resp;
          if (grpc::Status st = maps_.ListMaps(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
          Json maps = Json::array();
          for (const v1::MapInfo& m : resp.maps()) maps.push_back(MapToJson(m));
          SendJson(res, {{"maps", maps}});
        }));

  h.Get("/api/v1/sweeps", guard([this](const Request& q, Response& res) {
          v1::ListSweepsRequest req;
          std::int64_t size = 100;
          if (q.has_param("page_size") && !ParseInt(q.get_param_value("page_size"), "page_size", 1, 1000, size, res)) {
            return;
          }
          req.set_page_size(static_cast<int>(size));
          req.set_page_token(q.get_param_value("page_token"));
          v1::ListSweepsResponse resp;
          if (grpc::Status st = sweeps_.ListSweeps(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
          Json list = Json::array();
          for (const v1::Sweep& s : resp.sweeps()) list.push_back(SweepToJson(s));
          SendJson(res, {{"sweeps", list}, {"next_page_token", resp.next_page_token()}});
        }));

  // The body is the sweep spec itself (docs/SWEEPS.md), validated by the
  // same code as gRPC's CreateSweep; ?preset=NAME instead of a body.
  h.Post("/api/v1/sweeps", guard([this](const Request& q, Response& res) {
           v1::CreateSweepRequest req;
           const bool has_preset = q.has_param("preset");
           if (has_preset && !q.body.empty()) {
             return SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
                              "preset: give a spec as the body or ?preset=NAME, not both");
           }
           if (!has_preset && q.body.empty()) {
             return SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
                              "body: empty; send a sweep spec (JSON) or use ?preset=NAME");
           }
           if (has_preset) {
             req.set_preset(q.get_param_value("preset"));
           } else {
             req.set_spec_json(q.body);
           }
           bool record = false;
           if (q.has_param("record_telemetry") &&
               !ParseBool(q.get_param_value("record_telemetry"), "record_telemetry", record, res)) {
             return;
           }
           req.set_record_telemetry(record);
           v1::CreateSweepResponse resp;
           if (grpc::Status st = sweeps_.CreateSweep(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
           res.set_header("Location", "/api/v1/sweeps/" + std::to_string(resp.sweep().id()));
           SendJson(res, {{"sweep", SweepToJson(resp.sweep())}}, 201);
         }));

  h.Get(R"(/api/v1/sweeps/([^/:]+))", guard([this](const Request& q, Response& res) {
          std::int64_t id = 0;
          if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
          v1::GetSweepRequest req;
          req.set_id(id);
          v1::GetSweepResponse resp;
          if (grpc::Status st = sweeps_.GetSweep(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
          Json j = SweepToJson(resp.sweep());
          j["spec"] = Json::parse(resp.sweep().spec_json(), nullptr, false);
          SendJson(res, {{"sweep", j}});
        }));

  auto cancel = guard([this](const Request& q, Response& res) {
    std::int64_t id = 0;
    if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
    v1::CancelSweepRequest req;
    req.set_id(id);
    v1::CancelSweepResponse resp;
    if (grpc::Status st = sweeps_.CancelSweep(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
    SendJson(res, {{"sweep", SweepToJson(resp.sweep())}, {"done_before_cancel", resp.done_before_cancel()}});
  });
  h.Post(R"(/api/v1/sweeps/([^/:]+):cancel)", cancel);
  h.Post(R"(/api/v1/sweeps/([^/:]+)/cancel)", cancel);

  h.Get(R"(/api/v1/sweeps/([^/:]+)/results)", guard([this](const Request& q, Response& res) {
          std::int64_t id = 0, bootstrap = 0;
          std::uint64_t seed = 0;
          if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
          if (q.has_param("bootstrap") &&
              !ParseInt(q.get_param_value("bootstrap"), "bootstrap", 0, 1'000'000, bootstrap, res)) {
            return;
          }
          if (q.has_param("seed") && !ParseUint(q.get_param_value("seed"), "seed", seed, res)) return;
          v1::GetSweepResultsRequest req;
          req.set_id(id);
          req.set_bootstrap(static_cast<int>(bootstrap));
          req.set_seed(seed);
          v1::GetSweepResultsResponse resp;
          if (grpc::Status st = sweeps_.GetSweepResults(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
          SendJson(res, {{"trials", resp.trials()}, {"report", Json::parse(resp.report_json(), nullptr, false)}});
        }));

  // The trial table, as `vigil export` writes it; streamed from the store.
  h.Get(R"(/api/v1/sweeps/([^/:]+)/results\.csv)", guard([this](const Request& q, Response& res) {
          std::int64_t id = 0;
          if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
          auto info = s_.store().GetSweep(id);
          if (!info.ok()) return SendSweepError(res, id, info.status());
          res.set_header("Content-Disposition", "attachment; filename=\"sweep-" + std::to_string(id) + ".csv\"");
          res.set_chunked_content_provider("text/csv", [this, id](std::size_t, httplib::DataSink& sink) {
            const std::string header = TrialCsvHeader();
            bool ok = sink.write(header.data(), header.size());
            if (ok) {
              std::string chunk;
              Status st = s_.store().ForEachCsvLine(id, [&](const std::string& line) {
                chunk += line;
                if (chunk.size() >= (64 << 10)) {
                  ok = sink.write(chunk.data(), chunk.size());
                  chunk.clear();
                }
                return ok;
              });
              if (ok && !chunk.empty()) ok = sink.write(chunk.data(), chunk.size());
              if (!st.ok()) spdlog::warn("REST export of sweep {}: {}", id, st.message());
            }
            if (ok) sink.done();
            return ok;
          });
        }));

  // Progress as Server-Sent Events ("progress"), until the sweep finishes.
  h.Get(R"(/api/v1/sweeps/([^/:]+)/events)", guard([this](const Request& q, Response& res) {
          std::int64_t id = 0;
          if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
          if (auto info = s_.store().GetSweep(id); !info.ok()) return SendSweepError(res, id, info.status());
          StreamEvents(res, [this, id](const std::function<bool(const std::string&)>& send) {
            return FollowSweep(s_, id, [&](const v1::SweepProgress& p) {
              return send(Event("progress", ProgressToJson(p)));
            });
          });
        }));

  h.Get(R"(/api/v1/sweeps/([^/:]+)/trials/([^/:]+))", guard([this](const Request& q, Response& res) {
          std::int64_t id = 0, index = 0;
          if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
          if (!ParseInt(q.matches[2], "index", 0, kMaxId, index, res)) return;
          // The sweep first, so that the error names the path's "id".
          if (auto info = s_.store().GetSweep(id); !info.ok()) return SendSweepError(res, id, info.status());
          v1::GetTrialRequest req;
          req.set_sweep_id(id);
          req.set_index(index);
          v1::GetTrialResponse resp;
          if (grpc::Status st = trials_.GetTrial(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
          SendJson(res, {{"trial", TrialToJson(resp)}});
        }));

  // Live telemetry as Server-Sent Events ("frame"), from now to the end.
  h.Get(R"(/api/v1/sweeps/([^/:]+)/trials/([^/:]+)/telemetry)", guard([this](const Request& q, Response& res) {
          std::int64_t id = 0, index = 0;
          if (!ParseInt(q.matches[1], "id", 1, kMaxId, id, res)) return;
          if (!ParseInt(q.matches[2], "index", 0, kMaxId, index, res)) return;
          auto info = s_.store().GetSweep(id);
          if (!info.ok()) return SendSweepError(res, id, info.status());
          if (index >= info->total) {
            return SendError(res, grpc::StatusCode::NOT_FOUND,
                             "index: sweep " + std::to_string(id) + " has trials 0.." + std::to_string(info->total - 1));
          }
          auto t = s_.store().GetTrial(id, index);
          if (!t.ok()) return SendError(res, ToGrpc(t.status()));
          if (t->state == TrialPhase::kDone || t->state == TrialPhase::kFailed) {
            return SendError(res, grpc::StatusCode::FAILED_PRECONDITION,
                             "index: trial " + std::to_string(index) + " has finished; its telemetry is only live");
          }
          StreamEvents(res, [this, id, index](const std::function<bool(const std::string&)>& send) {
            return FollowTrial(s_, id, index, [&](const v1::TelemetryFrame& f) {
              return send(Event("frame", FrameToJson(f)));
            });
          });
        }));
}

}  // namespace vigil::server
