#include "server/rest_api.h"

#include "server/http_message.h"
#include <spdlog/spdlog.h>

#include <strings.h>

#include <charconv>
#include <filesystem>

#include "proto/rpc_credentials.h"
#include "server/rest_routes.h"
#include "server/rest_server.h"
#include "server/rest_util.h"
#include "server/static_files.h"

namespace vigil::server {

using http::Request;
using http::Response;

namespace {

void OfferGzipOnly(Request& req) {
  auto it = req.headers.find("Accept-Encoding");
  if (it == req.headers.end()) return;
  it->second = it->second.find("gzip") != std::string::npos ? "gzip" : "identity";
}

// A body follows the headers (RFC 9112, 6.3: a request with neither header
// has none).
bool HasBody(const Request& req) {
  return req.has_header("Transfer-Encoding") ||
         (req.has_header("Content-Length") && req.get_header_value("Content-Length") != "0");
}

std::string TooLarge(std::int64_t limit) {
  return "body: larger than the limit of " + std::to_string(limit) + " bytes (--max-request-bytes)";
}

// Reads a POST's body into req.body, held to `limit` bytes however it is
// sent (Content-Length, chunked, compressed: the decoded bytes count);
// false after answering. The route handlers read req.body; the request is
// a mutable object the server hands over as const.
bool ReadBody(const Request& req, Response& res, const http::ContentReader& reader, std::int64_t limit) {
  const bool chunked = req.has_header("Transfer-Encoding");
  if (!chunked && !req.has_header("Content-Length")) return true;
  auto refuse = [&](grpc::StatusCode code, const std::string& message, int http) {
    SendError(res, code, message, http);
    LimitedHttpServer::CloseAfter(res);  // what is left unread would be taken for the next request
    return false;
  };
  if (chunked && req.has_header("Content-Length")) {
    return refuse(grpc::StatusCode::INVALID_ARGUMENT, "Transfer-Encoding: not with a Content-Length", 400);
  }
  if (chunked && strcasecmp(req.get_header_value("Transfer-Encoding").c_str(), "chunked") != 0) {
    return refuse(grpc::StatusCode::INVALID_ARGUMENT,
                  "Transfer-Encoding: '" + req.get_header_value("Transfer-Encoding").substr(0, 40) +
                      "' is not supported (only chunked)",
                  400);
  }
  if (req.is_multipart_form_data()) {
    return refuse(grpc::StatusCode::INVALID_ARGUMENT, "Content-Type: multipart/form-data is not accepted", 415);
  }
  std::string body;
  bool over = false;
  const bool ok = reader([&](const char* data, std::size_t n) {
    if (body.size() + n > static_cast<std::size_t>(limit)) {
      over = true;
      return false;
    }
    body.append(data, n);
    return true;
  });
  if (!ok) {
    const LimitedHttpServer::Cut cut = LimitedHttpServer::LastCut();
    if (over || cut == LimitedHttpServer::Cut::kBodyBytes) {
      return refuse(grpc::StatusCode::RESOURCE_EXHAUSTED, TooLarge(limit), 413);
    }
    if (cut == LimitedHttpServer::Cut::kBodyDeadline) {
      return refuse(grpc::StatusCode::DEADLINE_EXCEEDED, "body: not received in time", 408);
    }
    return refuse(grpc::StatusCode::INVALID_ARGUMENT, "body: malformed or cut short", 400);
  }
  const_cast<Request&>(req).body = std::move(body);
  return true;
}

// Answers the server makes itself (no route, a limit, a malformed
// request) get the same error shape as the routes'.
void AnswerServerError(const ServerState& s, const Request& req, Response& res) {
  if (!res.body.empty()) return;
  SetPageHeaders(res);
  // A limit of LimitedHttpServer's cut the request short.
  const LimitedHttpServer::Cut cut = LimitedHttpServer::LastCut();
  if (cut == LimitedHttpServer::Cut::kHeaderDeadline) {
    SendError(res, grpc::StatusCode::DEADLINE_EXCEEDED,
              "request: headers not received in time (" + std::to_string(s.options().http_header_timeout_ms) +
                  " ms, --http-header-timeout-ms; 1 s while other connections wait for a thread)",
              408);
  } else if (cut == LimitedHttpServer::Cut::kHeaderBytes) {
    SendError(res, grpc::StatusCode::RESOURCE_EXHAUSTED, "request: headers larger than 64 KiB", 431);
  } else if (cut == LimitedHttpServer::Cut::kBodyDeadline) {
    SendError(res, grpc::StatusCode::DEADLINE_EXCEEDED, "body: not received in time", 408);
  } else if (res.status == 413 || cut == LimitedHttpServer::Cut::kBodyBytes) {
    SendError(res, grpc::StatusCode::RESOURCE_EXHAUSTED, TooLarge(s.options().max_request_bytes), 413);
  } else if (res.status == 404) {
    SendError(res, grpc::StatusCode::NOT_FOUND, "path: no route " + req.method + " " + req.path.substr(0, 200), 404);
  } else if (res.status == 416) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT, "Range: not a byte range (bytes=FIRST-LAST, FIRST- or -SUFFIX)",
              416);
  } else if (res.status >= 500) {
    SendError(res, grpc::StatusCode::INTERNAL, "internal error (HTTP " + std::to_string(res.status) + ")", res.status);
  } else {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT, "request: malformed (HTTP " + std::to_string(res.status) + ")",
              res.status);
  }
}

// A refusal before any route, of a request whose body is not read: the
// connection closes after it when a body follows.
LimitedHttpServer::Routing RefuseUnread(const Request& req, Response& res, grpc::StatusCode code,
                                        const std::string& message, int http) {
  SendError(res, code, message, http);
  if (HasBody(req)) LimitedHttpServer::CloseAfter(res);
  return LimitedHttpServer::Routing::kHandled;
}

// A Content-Length that is not a byte count is refused as soon as the
// headers are in (the server's parser refuses it too, and hands such a
// request here, read leniently). The connection is closed after the
// answer: where its body ends is unknown. Nothing of a body is read
// before the token check (PostGuard). Byte ranges are the static files'
// alone (StaticFiles: one range at most, read from the file); the server
// ignores Range everywhere else.
LimitedHttpServer::Routing PreRoute(const Request& req, Response& res) {
  // No control characters in a path, raw or %-encoded (the server has
  // decoded it): a NUL would end a file name early, a newline forge a log
  // line.
  if (const std::string bad = ControlCharacterIn(req.path); !bad.empty()) {
    SetPageHeaders(res);
    return RefuseUnread(req, res, grpc::StatusCode::INVALID_ARGUMENT,
                        "path: control character (" + bad + ") not allowed", 400);
  }
  // Only GET, HEAD and POST have routes. Any other method's body is not
  // read at all.
  if (req.method != "GET" && req.method != "HEAD" && req.method != "POST") {
    return RefuseUnread(req, res, grpc::StatusCode::NOT_FOUND,
                        "path: no route " + req.method + " " + req.path.substr(0, 200), 404);
  }
  // Only gzip (fast, and taken by every browser) is on offer: the request
  // says "gzip" or "identity" from here on (the server and StaticFiles
  // read it). The request is a mutable object the server hands over as
  // const.
  OfferGzipOnly(const_cast<Request&>(req));
  if (!req.has_header("Content-Length")) return LimitedHttpServer::Routing::kUnhandled;
  const std::string text = req.get_header_value("Content-Length");
  std::uint64_t length = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), length);
  if (!text.empty() && r.ec == std::errc() && r.ptr == text.data() + text.size()) {
    return LimitedHttpServer::Routing::kUnhandled;
  }
  SendError(res, grpc::StatusCode::INVALID_ARGUMENT, "Content-Length: '" + text.substr(0, 40) + "' is not a byte count",
            400);
  LimitedHttpServer::CloseAfter(res);
  return LimitedHttpServer::Routing::kHandled;
}

// A route that throws is the server's fault: a 500 in the same shape.
void AnswerException(const Request& req, Response& res, std::exception_ptr ep) {
  std::string what = "unknown exception";
  try {
    std::rethrow_exception(ep);
  } catch (const std::exception& e) {
    what = e.what();
  } catch (...) {
  }
  spdlog::error("REST {} {}: {}", req.method, req.path.substr(0, 200), what);
  SendError(res, grpc::StatusCode::INTERNAL, "internal error", 500);
}

// Every route but /healthz needs the token when one is configured.
bool Admitted(const ServerState& s, const Request& req, Response& res) {
  const std::string& token = s.options().token;
  if (!token.empty() && !BearerMatches(req.get_header_value("Authorization"), token)) {
    res.set_header("WWW-Authenticate", "Bearer");
    SendError(res, grpc::StatusCode::UNAUTHENTICATED, "unauthenticated");
    return false;
  }
  return true;
}

// A GET route behind the token. The route calls the services in-process,
// with a null ServerContext: they admit that only inside the
// InProcessAdmission held here, after the token check.
LimitedHttpServer::Handler Guard(const ServerState& s, LimitedHttpServer::Handler route) {
  return [state = &s, route = std::move(route)](const Request& req, Response& res) {
    if (!Admitted(*state, req, res)) return;
    ServerState::InProcessAdmission in_process;
    route(req, res);
  };
}

// A POST route behind the token. Its body is read here, after the token
// check: a caller without the token gets its 401 with nothing of the body
// read (and the connection closed, the body unread), and every body is
// held to --max-request-bytes as it comes in, chunked or not.
LimitedHttpServer::HandlerWithContentReader PostGuard(const ServerState& s, LimitedHttpServer::Handler route) {
  return [state = &s, route = std::move(route)](const Request& req, Response& res, const http::ContentReader& reader) {
    if (!Admitted(*state, req, res)) {
      if (HasBody(req)) LimitedHttpServer::CloseAfter(res);
      return;
    }
    if (!ReadBody(req, res, reader, state->options().max_request_bytes)) return;
    ServerState::InProcessAdmission in_process;
    route(req, res);
  };
}

// No token needed: it says whether vigild can do its work (the database
// answers and can be written), and what is wrong if not; 503 then, so
// that `curl -f` and container health checks see it.
void Healthz(ServerState& s, Response& res) {
  const ServerState::Health health = s.CheckHealth();
  SendJson(res, {{"status", health.serving ? "SERVING" : "NOT_SERVING"}, {"database", health.database}},
           health.serving ? 200 : 503);
}

void ServeMetrics(ServerState& s, Response& res) {
  const std::int64_t now = ServerState::NowMs();
  auto totals = s.store().CountTotals(now - s.options().lease_ms);
  if (!totals.ok()) {
    SendError(res, ToGrpc(totals.status()));
    return;
  }
  s.metrics().SetReplayWorlds(static_cast<std::int64_t>(s.worlds().size()));
  res.set_content(s.metrics().Render(totals.value(), s.store().Stats(), now), "text/plain; version=0.0.4; charset=utf-8");
}

// Any POST no route takes: a 404 without reading its body.
void NoPostRoute(const Request& req, Response& res, const http::ContentReader&) {
  SendError(res, grpc::StatusCode::NOT_FOUND, "path: no route POST " + req.path.substr(0, 200), 404);
  if (HasBody(req)) LimitedHttpServer::CloseAfter(res);
}

// The page: static files, no token (it must load to ask for one; every
// call it makes carries the token). Any GET or HEAD no route takes is a
// file of the web root or a 404 (StaticFiles: inside the real root only,
// streamed, one byte range at most, the page's headers on every answer).
void ServeWebRoot(LimitedHttpServer& h, const std::string& root) {
  if (root.empty()) return;
  auto files = std::make_shared<StaticFiles>(root);
  if (!files->ok()) {
    spdlog::warn("--web-root {}: not a folder (or the root of the file system); the page is not served", root);
    return;
  }
  h.Get(".*", [files](const Request& req, Response& res) { files->Serve(req, res); });
}

}  // namespace


RestApi::RestApi(ServerState& state, SweepServiceImpl& sweeps, TrialServiceImpl& trials, WorkerServiceImpl& workers,
                 MapServiceImpl& maps)
    : s_(state), sweeps_(sweeps), trials_(trials), workers_(workers), maps_(maps) {
  const ServerOptions& o = state.options();
  HttpLimits limits;
  limits.threads = static_cast<std::size_t>(o.http_threads);
  // Twice as many may wait for a thread as are served; more are refused
  // at once (with the default 256 threads, 768 connections in all, within
  // the usual limit of 1024 open files).
  limits.queue = 2 * limits.threads;
  limits.header_timeout = std::chrono::milliseconds(o.http_header_timeout_ms);
  limits.body_bytes = static_cast<std::size_t>(o.max_request_bytes);
  // With TLS configured for gRPC, HTTPS with the same certificate.
  http_ = std::make_unique<LimitedHttpServer>(limits, o.tls_cert, o.tls_key);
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
  port = http_->Bind(host, port);
  if (port <= 0) return Status::IoError("--http-listen: cannot bind " + listen);
  thread_ = std::thread([this] { http_->Listen(); });
  return port;
}

void RestApi::Stop() {
  if (http_) http_->Stop();
  if (thread_.joinable()) thread_.join();
}

void RestApi::Routes() {
  LimitedHttpServer& h = *http_;
  // Pollers keep connections alive; each holds a thread while it does.
  // 256 threads: a poller per lab member's script and a live stream per
  // open browser tab, with room to spare; a thread is mostly an idle stack.
  // (--http-threads, default 256; the pool, its queue, the deadlines,
  // keep-alive and the body limit are LimitedHttpServer's.)
  // Every answer, a route's, an error's or a file's, carries nosniff (a
  // JSON error echoes the client's path; no browser may take it for a page
  // or a script). The page's files, and the errors the server or the
  // pre-routing handler make before any route, carry the page's other
  // headers too (SetPageHeaders). Not the API's answers, where a CSP has
  // no use: with it on every answer, the browser test of a live trial
  // (tests/web, case 6) saw the viewer's frames stop.
  h.set_default_headers({{"X-Content-Type-Options", "nosniff"}});
  h.set_logger([this](const Request&, const Response& res) { s_.metrics().CountCall(Api::kRest, CodeOfHttp(res.status)); });
  h.set_error_handler([this](const Request& req, Response& res) { AnswerServerError(s_, req, res); });
  h.set_pre_routing_handler(PreRoute);
  h.set_exception_handler(AnswerException);
  h.Get("/healthz", [this](const Request&, Response& res) { Healthz(s_, res); });
  h.Get("/metrics", Guard(s_, [this](const Request&, Response& res) { ServeMetrics(s_, res); }));
  // Each resource's table, every route behind the token.
  RestContext ctx{s_, sweeps_, trials_, workers_, maps_};
  for (RouteTable (*table)(RestContext&) : {SweepRoutes, TrialRoutes, MapRoutes, WorkerRoutes}) {
    for (RestRoute& r : table(ctx)) {
      if (r.method == RestRoute::Method::kGet) {
        h.Get(r.pattern, Guard(s_, std::move(r.handler)));
      } else {
        h.Post(r.pattern, PostGuard(s_, std::move(r.handler)));
      }
    }
  }
  h.Post(".*", NoPostRoute);
  ServeWebRoot(h, s_.options().web_root);
}

}  // namespace vigil::server
