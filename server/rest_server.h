// LimitedHttpServer: the cpp-httplib server under the REST API, with the
// limits cpp-httplib 0.11 does not have, so that a client without the token
// cannot exhaust vigild (SPEC.md, section 6):
//   - a deadline for a request's headers (from its first byte to its blank
//     line) and one for its body, not just a timeout per read: a client
//     that sends one byte a second is cut off at the deadline; while other
//     connections wait for a thread, headers get 1 s at most;
//   - at most 64 KiB of request line and headers (httplib would grow one
//     header line without a newline for ever);
//   - a body without a Content-Length (chunked, or up to EOF) is cut off
//     after twice the body limit of raw bytes (chunk framing included);
//     RestApi's content receivers hold the decoded body to the limit itself;
//   - a fixed pool of threads, one per open connection (httplib's model),
//     and a bounded queue of accepted connections waiting for one; beyond
//     that a connection is answered 503 and closed at once. A kept-alive
//     connection waiting for its next request is closed as soon as another
//     connection waits for a thread;
//   - Stop() cuts every open connection (a live stream would otherwise hold
//     the shutdown for ever).
// It replaces httplib's per-connection loop (process_and_close_socket, a
// private virtual of httplib::Server, overridden here) with one over a
// Stream of its own that enforces the deadlines and budgets, plain or TLS
// (the TLS handshake has the header deadline too). Request parsing,
// routing and responses stay httplib's.
#pragma once

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <set>
#include <string>

namespace vigil::server {

struct HttpLimits {
  std::size_t threads = 256;  // connections served at once
  std::size_t queue = 256;    // accepted connections waiting for a thread
  std::chrono::milliseconds header_timeout{10000};
  std::chrono::milliseconds body_timeout{60000};
  std::chrono::milliseconds idle_timeout{5000};  // a kept-alive connection between requests
  std::chrono::milliseconds io_timeout{30000};   // any one read or write
  std::size_t header_bytes = 64 << 10;
  std::size_t body_bytes = 4 << 20;  // --max-request-bytes
  std::size_t keep_alive_requests = 100;
};

class LimitedHttpServer : public httplib::Server {
 public:
  // TLS when cert and key are given.
  LimitedHttpServer(HttpLimits limits, const std::string& tls_cert = "", const std::string& tls_key = "");
  ~LimitedHttpServer() override;

  bool is_valid() const override;
  // Cuts every open connection, then stops httplib's accept loop.
  void Stop();

  // For handlers, on the thread that serves the request (no-ops elsewhere):
  // the request's headers are in (the pre-routing handler calls it; the
  // body deadline starts);
  static void HeadersIn(const httplib::Request& req);
  // its body is in, or will not be read (no deadline any more);
  static void BodyIn();
  // the connection is closed after this response (a body left unread
  // would be taken for the next request);
  static void CloseAfter(httplib::Response& res);
  // whether the client has closed or reset the connection (a stream asks
  // while it has nothing to write: a write would find out only once the
  // socket's buffer is full). A client that shuts down its sending side
  // counts as gone: nothing can follow on a stream's connection;
  static bool ClientGone();
  // why the last read failed, if it was a limit of ours.
  enum class Cut { kNone, kHeaderDeadline, kBodyDeadline, kHeaderBytes, kBodyBytes };
  static Cut LastCut();

  struct Connection;  // rest_server.cc

 private:
  bool process_and_close_socket(socket_t sock) override;
  bool Serve(Connection& c);

  HttpLimits limits_;
  struct Tls;
  std::unique_ptr<Tls> tls_;
  std::shared_ptr<std::atomic<std::size_t>> waiting_;  // connections queued for a thread
  std::mutex open_mu_;
  std::set<int> open_;  // sockets being served; Stop() shuts them down
  bool stopping_ = false;
};

}  // namespace vigil::server
