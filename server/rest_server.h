// LimitedHttpServer: the HTTP/1.1 server under the REST API, on Boost.Beast
// (its request parser) and Boost.Asio (sockets, TLS), with the limits that
// keep a client without the token from exhausting vigild (SPEC.md, section 6):
//   - a deadline for a request's headers (from its first byte to its blank
//     line) and one for its body, not just a timeout per read: a client
//     that sends one byte a second is cut off at the deadline; while other
//     connections wait for a thread, headers get 1 s at most;
//   - at most 64 KiB of request line and headers;
//   - a body without a Content-Length (chunked) is cut off after twice the
//     body limit of raw bytes (chunk framing included); RestApi's content
//     receivers hold the decoded body to the limit itself;
//   - a fixed pool of threads, one per open connection (a route blocks its
//     thread, a live stream holds it), and a bounded queue of accepted
//     connections waiting for one (BoundedPool); beyond that a connection
//     is answered 503 and closed at once. A kept-alive connection waiting
//     for its next request is closed as soon as another connection waits
//     for a thread;
//   - Stop() cuts every open connection (a live stream would otherwise hold
//     the shutdown for ever).
// Each connection runs on its thread, which waits in short slices, so that
// a deadline, the pressure of a waiting connection or Stop() ends any wait.
// A plain socket is non-blocking and read and written on that thread
// (poll between); a TLS one goes through Asio's ssl::stream, its
// operations run by two I/O threads on the socket's strand while the
// connection's thread waits for them (and cancels them). The TLS
// handshake has the header deadline too.
//
// Routing is a list of (method, regex over the decoded path, handler), in
// the order added; GET routes answer HEAD too (the body is not sent). A
// pre-routing handler sees every request first, an error handler every
// answer of status 400 or more (it words the error), a logger every answer
// written. Bodies in memory, and chunked ones, are gzip-compressed for a
// client that takes gzip when their type compresses (text/*, JSON, SVG;
// never an event stream).
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "server/http_message.h"

namespace vigil::server {

class BoundedPool;

struct HttpLimits {
  std::size_t threads = 256;  // connections served at once
  std::size_t queue = 256;    // accepted connections waiting for a thread
  std::chrono::milliseconds header_timeout{10000};
  std::chrono::milliseconds body_timeout{60000};
  std::chrono::milliseconds idle_timeout{5000};  // a kept-alive connection between requests
  std::chrono::milliseconds io_timeout{30000};   // any one write
  std::size_t header_bytes = 64 << 10;
  std::size_t body_bytes = 4 << 20;  // --max-request-bytes
  std::size_t keep_alive_requests = 100;
};

class LimitedHttpServer {
 public:
  using Handler = std::function<void(const http::Request&, http::Response&)>;
  using HandlerWithContentReader =
      std::function<void(const http::Request&, http::Response&, const http::ContentReader&)>;
  enum class Routing { kHandled, kUnhandled };
  using PreRoutingHandler = std::function<Routing(const http::Request&, http::Response&)>;
  using ExceptionHandler = std::function<void(const http::Request&, http::Response&, std::exception_ptr)>;

  // TLS when cert and key are given.
  LimitedHttpServer(HttpLimits limits, const std::string& tls_cert = "", const std::string& tls_key = "");
  ~LimitedHttpServer();  // Stop()s
  LimitedHttpServer(const LimitedHttpServer&) = delete;
  LimitedHttpServer& operator=(const LimitedHttpServer&) = delete;

  // False when a certificate and key were given and are not usable.
  bool is_valid() const;

  // Routes and hooks; set before Listen().
  void Get(const std::string& pattern, Handler handler);
  void Post(const std::string& pattern, HandlerWithContentReader handler);
  void set_pre_routing_handler(PreRoutingHandler h) { pre_routing_ = std::move(h); }
  void set_error_handler(Handler h) { error_handler_ = std::move(h); }
  void set_exception_handler(ExceptionHandler h) { exception_handler_ = std::move(h); }
  void set_logger(Handler h) { logger_ = std::move(h); }
  // Set on every answer that has no value of its own for them.
  void set_default_headers(http::Headers h) { default_headers_ = std::move(h); }

  // Binds host:port (port 0 picks one, SO_REUSEADDR only: a second vigild
  // cannot share the port); the port bound, or -1.
  int Bind(const std::string& host, int port);
  // Accepts and serves until Stop(); returns once every connection is done.
  void Listen();
  // Cuts every open connection and ends Listen(). Thread-safe.
  void Stop();

  // For handlers, on the thread that serves the request:
  // the connection is closed after this response (a body left unread
  // would be taken for the next request);
  static void CloseAfter(http::Response& res);
  // whether the client has closed or reset the connection (a stream asks
  // while it has nothing to write: a write would find out only once the
  // socket's buffer is full). A client that shuts down its sending side
  // counts as gone: nothing can follow on a stream's connection. False off
  // a connection's thread;
  static bool ClientGone();
  // why the last read failed, if it was a limit of ours.
  enum class Cut { kNone, kHeaderDeadline, kBodyDeadline, kHeaderBytes, kBodyBytes };
  static Cut LastCut();

  struct Connection;  // rest_server.cc
  struct Impl;        // rest_server.cc: the Asio and TLS state

 private:
  struct Route {
    std::string method;
    std::regex pattern;
    Handler handler;
    HandlerWithContentReader reader_handler;
  };
  template <class Stream>
  void Serve(Connection& c, Stream& stream);
  template <class Stream>
  bool ServeRequest(Connection& c, Stream& stream, std::size_t left);  // `left`: requests after this one
  // Answers a request whose head Beast did not take (408, 431, 400, or the
  // pre-routing handler's words), or nothing when nothing came.
  template <class Stream>
  void AnswerUnparsed(Connection& c, Stream& stream, bool got_header, std::size_t header_end);
  // Routes `req` (the pre-routing handler first); sets res.status.
  void Dispatch(http::Request& req, http::Response& res, const http::ContentReader& reader);
  // Writes the answer (the error handler's words for a status of 400 or
  // more, the default headers, gzip, framing), then logs it.
  template <class Stream>
  void Respond(Connection& c, Stream& s, const http::Request& req, http::Response& res, bool close,
               std::size_t left);
  // The default headers, Connection (or Keep-Alive with the requests
  // left), Accept-Ranges for HEAD, a Content-Type for content.
  void SetConnectionHeaders(const http::Request& req, http::Response& res, bool close, std::size_t left) const;
  void ServeSocket(int fd);
  void Refuse(int fd);

  HttpLimits limits_;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<BoundedPool> pool_;
  std::vector<Route> routes_;
  PreRoutingHandler pre_routing_;
  Handler error_handler_, logger_;
  ExceptionHandler exception_handler_;
  http::Headers default_headers_;
  std::mutex open_mu_;
  std::set<int> open_;  // sockets being served; Stop() shuts them down
  std::atomic<bool> stopping_{false};
};

}  // namespace vigil::server
