#include "server/rest_api.h"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <filesystem>

#include "proto/rpc_credentials.h"
#include "server/rest_routes.h"
#include "server/rest_util.h"

namespace vigil::server {

using httplib::Request;
using httplib::Response;

namespace {

void OfferGzipOnly(Request& req) {
  auto it = req.headers.find("Accept-Encoding");
  if (it == req.headers.end()) return;
  it->second = it->second.find("gzip") != std::string::npos ? "gzip" : "identity";
}

}  // namespace

RestApi::RestApi(ServerState& state, SweepServiceImpl& sweeps, TrialServiceImpl& trials, WorkerServiceImpl& workers,
                 MapServiceImpl& maps)
    : s_(state), sweeps_(sweeps), trials_(trials), workers_(workers), maps_(maps) {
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
    // Debian's cpp-httplib answers "Accept-Encoding: br" with Brotli at its
    // top quality: half a second for a 100 kB script or report. Only gzip
    // (fast, and taken by every browser) is left on offer. The request is a
    // mutable object httplib hands over as const.
    OfferGzipOnly(const_cast<Request&>(req));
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
  auto guard = [this](httplib::Server::Handler route) {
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


  // Each resource's table, every route behind the token.
  RestContext ctx{s_, sweeps_, trials_, workers_, maps_};
  for (RouteTable (*table)(RestContext&) : {SweepRoutes, TrialRoutes, MapRoutes, WorkerRoutes}) {
    for (RestRoute& r : table(ctx)) {
      if (r.method == RestRoute::Method::kGet) {
        h.Get(r.pattern, guard(std::move(r.handler)));
      } else {
        h.Post(r.pattern, guard(std::move(r.handler)));
      }
    }
  }

  // The page: static files, no token (it must load to ask for one; every
  // call it makes carries the token). httplib serves a file before it tries
  // the routes, and refuses paths with "..".
  const std::string& root = s_.options().web_root;
  if (!root.empty()) {
    if (!h.set_mount_point("/", root)) {
      spdlog::warn("--web-root {}: not a folder; the page is not served", root);
    }
    h.set_file_extension_and_mimetype_mapping("mjs", "text/javascript");
    h.set_file_request_handler([](const Request& req, Response& res) {
      res.set_header("X-Content-Type-Options", "nosniff");
      res.set_header("Cache-Control", "no-cache");
      if (req.path == "/" || req.path.ends_with(".html")) {
        // Only this origin's scripts, styles and images; uPlot sets inline
        // styles, and the page draws images it fetched as blobs.
        res.set_header("Content-Security-Policy",
                       "default-src 'self'; img-src 'self' blob: data:; style-src 'self' 'unsafe-inline'; "
                       "object-src 'none'; base-uri 'none'; frame-ancestors 'none'");
      }
    });
  }
}

}  // namespace vigil::server
