#include "server/rest_server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <condition_variable>
#include <cstring>
#include <deque>
#include <functional>
#include <thread>
#include <vector>

namespace vigil::server {

using Clock = std::chrono::steady_clock;

struct LimitedHttpServer::Tls {
  SSL_CTX* ctx = nullptr;
  ~Tls() {
    if (ctx) SSL_CTX_free(ctx);
  }
};

namespace {

// Set on the accept thread while a connection the queue has no room for is
// refused: process_and_close_socket then answers 503 instead of serving.
thread_local bool t_refuse = false;

// httplib's ThreadPool, with a bound on the connections waiting.
class BoundedPool : public httplib::TaskQueue {
 public:
  BoundedPool(std::size_t threads, std::size_t queue, std::shared_ptr<std::atomic<std::size_t>> waiting)
      : max_queue_(queue), waiting_(std::move(waiting)) {
    for (std::size_t i = 0; i < threads; ++i) threads_.emplace_back([this] { Run(); });
  }
  void enqueue(std::function<void()> fn) override {
    {
      std::lock_guard lock(mu_);
      if (jobs_.size() < max_queue_) {
        jobs_.push_back(std::move(fn));
        waiting_->store(jobs_.size());
        cv_.notify_one();
        return;
      }
    }
    // No room: the job runs here, at once, and only answers 503.
    t_refuse = true;
    fn();
    t_refuse = false;
  }
  void shutdown() override {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

 private:
  void Run() {
    for (;;) {
      std::function<void()> fn;
      {
        std::unique_lock lock(mu_);
        cv_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
        if (jobs_.empty()) return;  // stopping, nothing left
        fn = std::move(jobs_.front());
        jobs_.pop_front();
        waiting_->store(jobs_.size());
      }
      fn();
    }
  }

  const std::size_t max_queue_;
  std::shared_ptr<std::atomic<std::size_t>> waiting_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  std::vector<std::thread> threads_;
  bool stop_ = false;
};

constexpr std::chrono::milliseconds kPressureGrace{1000};

// Milliseconds left until `deadline`, at most `cap`, at least 0.
int MsLeft(Clock::time_point deadline, std::chrono::milliseconds cap) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::max<std::int64_t>(0, std::min(left, cap).count()));
}

bool WaitFor(int fd, short events, int ms) {
  pollfd p{fd, events, 0};
  for (;;) {
    const int r = poll(&p, 1, ms);
    if (r < 0 && errno == EINTR) continue;
    return r > 0;
  }
}

void AddressOf(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage a{};
  socklen_t len = sizeof a;
  if ((peer ? getpeername(fd, reinterpret_cast<sockaddr*>(&a), &len)
            : getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len)) != 0) {
    return;
  }
  char host[NI_MAXHOST], serv[NI_MAXSERV];
  if (getnameinfo(reinterpret_cast<sockaddr*>(&a), len, host, sizeof host, serv, sizeof serv,
                  NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host;
    port = std::atoi(serv);
  }
}

}  // namespace

// One connection: its socket (non-blocking), TLS session if any, and the
// phase of the request being read, which sets the deadline and the budget.
struct LimitedHttpServer::Connection {
  enum class Phase { kHeaders, kBody, kHandling };
  int fd = -1;
  SSL* ssl = nullptr;
  const HttpLimits* limits = nullptr;
  const std::atomic<std::size_t>* waiting = nullptr;  // connections queued for a thread
  Phase phase = Phase::kHeaders;
  Clock::time_point started;
  Clock::time_point deadline = Clock::time_point::max();
  std::size_t budget = SIZE_MAX;  // bytes this phase may still read
  bool close = false;
  Cut cut = Cut::kNone;
  // Read-ahead: httplib reads request lines a byte at a time.
  char buf[4096];
  std::size_t off = 0, len = 0;

  void StartRequest() {
    phase = Phase::kHeaders;
    started = Clock::now();
    deadline = started + limits->header_timeout;
    budget = limits->header_bytes;
    cut = Cut::kNone;
  }

  // 1..n bytes into `out`, 0 at EOF, -1 on an error or a limit.
  ssize_t Read(char* out, std::size_t n) {
    if (off == len) {
      const ssize_t got = Fill();
      if (got <= 0) return got;
    }
    std::size_t take = std::min(n, len - off);
    if (take > budget) {
      // Over this phase's budget: what is within it is read, then nothing.
      if (budget == 0) {
        cut = phase == Phase::kHeaders ? Cut::kHeaderBytes : Cut::kBodyBytes;
        return -1;
      }
      take = budget;
    }
    std::memcpy(out, buf + off, take);
    off += take;
    if (budget != SIZE_MAX) budget -= take;
    return static_cast<ssize_t>(take);
  }

  // The deadline in force: while other connections wait for a thread, a
  // request still sending its headers has kPressureGrace from its start,
  // not the whole header timeout (a slow client must not keep the queue
  // waiting; real headers take one packet).
  Clock::time_point Deadline() const {
    if (phase == Phase::kHeaders && *waiting > 0) return std::min(deadline, started + kPressureGrace);
    return deadline;
  }
  bool Expired() {
    if (phase == Phase::kHandling || Clock::now() < Deadline()) return false;
    cut = phase == Phase::kHeaders ? Cut::kHeaderDeadline : Cut::kBodyDeadline;
    return true;
  }
  // Waits for `events`, at most io_timeout and never past the deadline;
  // false when neither came in time (`cut` says which).
  bool Wait(short events) {
    const auto io_end = Clock::now() + limits->io_timeout;
    for (;;) {
      if (Expired()) return false;
      const auto until = phase == Phase::kHandling ? io_end : std::min(io_end, Deadline());
      int ms = MsLeft(until, limits->io_timeout);
      // In slices while sending headers, so that the grace above applies
      // as soon as someone waits.
      if (phase == Phase::kHeaders) ms = std::min(ms, 100);
      if (WaitFor(fd, events, ms)) return true;
      if (Clock::now() >= io_end) return false;
    }
  }

  ssize_t Fill() {
    off = len = 0;
    for (;;) {
      if (Expired()) return -1;
      ssize_t n = 0;
      bool want_write = false;
      if (ssl) {
        ERR_clear_error();
        const int r = SSL_read(ssl, buf, sizeof buf);
        if (r > 0) {
          n = r;
        } else {
          const int e = SSL_get_error(ssl, r);
          if (e == SSL_ERROR_ZERO_RETURN) return 0;
          if (e != SSL_ERROR_WANT_READ && e != SSL_ERROR_WANT_WRITE) return -1;
          want_write = e == SSL_ERROR_WANT_WRITE;
          n = -2;
        }
      } else {
        n = recv(fd, buf, sizeof buf, 0);
        if (n == 0) return 0;
        if (n < 0) {
          if (errno == EINTR) continue;
          if (errno != EAGAIN && errno != EWOULDBLOCK) return -1;
          n = -2;
        }
      }
      if (n > 0) {
        len = static_cast<std::size_t>(n);
        return n;
      }
      if (!Wait(want_write ? POLLOUT : POLLIN)) return -1;
    }
  }

  ssize_t Write(const char* data, std::size_t n) {
    for (;;) {
      ssize_t w = 0;
      bool want_read = false;
      if (ssl) {
        ERR_clear_error();
        const int r = SSL_write(ssl, data, static_cast<int>(std::min<std::size_t>(n, INT32_MAX)));
        if (r > 0) return r;
        const int e = SSL_get_error(ssl, r);
        if (e != SSL_ERROR_WANT_READ && e != SSL_ERROR_WANT_WRITE) return -1;
        want_read = e == SSL_ERROR_WANT_READ;
        w = -2;
      } else {
        w = send(fd, data, n, MSG_NOSIGNAL);
        if (w >= 0) return w;
        if (errno == EINTR) continue;
        if (errno != EAGAIN && errno != EWOULDBLOCK) return -1;
      }
      if (!WaitFor(fd, want_read ? POLLIN : POLLOUT, static_cast<int>(limits->io_timeout.count()))) return -1;
    }
  }

  // Bytes are waiting (read ahead, or in a TLS record already decrypted).
  bool Buffered() const { return off < len || (ssl && SSL_pending(ssl) > 0); }
};

namespace {

thread_local LimitedHttpServer::Connection* t_conn = nullptr;

class ConnectionStream : public httplib::Stream {
 public:
  explicit ConnectionStream(LimitedHttpServer::Connection& c) : c_(c) {}
  bool is_readable() const override {
    return c_.Buffered() || WaitFor(c_.fd, POLLIN, static_cast<int>(c_.limits->io_timeout.count()));
  }
  bool is_writable() const override {
    return WaitFor(c_.fd, POLLOUT, static_cast<int>(c_.limits->io_timeout.count()));
  }
  ssize_t read(char* ptr, size_t size) override { return c_.Read(ptr, size); }
  ssize_t write(const char* ptr, size_t size) override { return c_.Write(ptr, size); }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { AddressOf(c_.fd, true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { AddressOf(c_.fd, false, ip, port); }
  socket_t socket() const override { return c_.fd; }

 private:
  LimitedHttpServer::Connection& c_;
};

}  // namespace

LimitedHttpServer::LimitedHttpServer(HttpLimits limits, const std::string& tls_cert, const std::string& tls_key)
    : limits_(limits), waiting_(std::make_shared<std::atomic<std::size_t>>(0)) {
  new_task_queue = [this] { return new BoundedPool(limits_.threads, limits_.queue, waiting_); };
  // httplib's default sets SO_REUSEPORT, which lets a second vigild bind
  // the same port and take half the connections: only SO_REUSEADDR here
  // (a restart may bind while old connections are in TIME_WAIT).
  set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  if (!tls_cert.empty()) {
    tls_ = std::make_unique<Tls>();
    tls_->ctx = SSL_CTX_new(TLS_server_method());
    if (tls_->ctx) {
      SSL_CTX_set_min_proto_version(tls_->ctx, TLS1_2_VERSION);
      SSL_CTX_set_mode(tls_->ctx, SSL_MODE_ENABLE_PARTIAL_WRITE | SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER);
      if (SSL_CTX_use_certificate_chain_file(tls_->ctx, tls_cert.c_str()) != 1 ||
          SSL_CTX_use_PrivateKey_file(tls_->ctx, tls_key.c_str(), SSL_FILETYPE_PEM) != 1 ||
          SSL_CTX_check_private_key(tls_->ctx) != 1) {
        SSL_CTX_free(tls_->ctx);
        tls_->ctx = nullptr;
      }
    }
  }
}

LimitedHttpServer::~LimitedHttpServer() = default;

bool LimitedHttpServer::is_valid() const { return !tls_ || tls_->ctx; }

void LimitedHttpServer::Stop() {
  {
    std::lock_guard lock(open_mu_);
    stopping_ = true;
    for (int fd : open_) ::shutdown(fd, SHUT_RDWR);
  }
  stop();
}

void LimitedHttpServer::HeadersIn(const httplib::Request& req) {
  Connection* c = t_conn;
  if (!c) return;
  c->phase = Connection::Phase::kBody;
  c->deadline = Clock::now() + c->limits->body_timeout;
  // A declared length is httplib's to hold to the limit (it reads that
  // many bytes, or skips them for its 413); any other body is cut off after
  // twice the limit of raw bytes, framing included.
  c->budget = req.has_header("Content-Length") ? SIZE_MAX : 2 * c->limits->body_bytes + (64 << 10);
}

void LimitedHttpServer::BodyIn() {
  if (Connection* c = t_conn) {
    c->phase = Connection::Phase::kHandling;
    c->deadline = Clock::time_point::max();
    c->budget = SIZE_MAX;
  }
}

void LimitedHttpServer::CloseAfter(httplib::Response& res) {
  res.set_header("Connection", "close");
  if (Connection* c = t_conn) c->close = true;
}

bool LimitedHttpServer::ClientGone() {
  Connection* c = t_conn;
  if (!c) return false;
  pollfd p{c->fd, POLLIN | POLLRDHUP, 0};
  if (poll(&p, 1, 0) <= 0) return false;
  if (p.revents & (POLLERR | POLLHUP | POLLRDHUP | POLLNVAL)) return true;
  if (p.revents & POLLIN) {
    // Bytes after the request (a pipelined one, a TLS alert) are not a
    // goodbye; an end of stream is.
    char byte;
    const ssize_t n = recv(c->fd, &byte, 1, MSG_PEEK | MSG_DONTWAIT);
    return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
  }
  return false;
}

LimitedHttpServer::Cut LimitedHttpServer::LastCut() { return t_conn ? t_conn->cut : Cut::kNone; }

bool LimitedHttpServer::process_and_close_socket(socket_t sock) {
  if (t_refuse) {
    // The queue is full: say so and close, without waiting for anything.
    static const std::string kBody =
        R"({"error": {"code": "UNAVAILABLE", "http": 503, "message": "server busy: too many connections"}})";
    static const std::string kBusy =
        "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nConnection: close\r\n"
        "Retry-After: 1\r\nX-Content-Type-Options: nosniff\r\nContent-Length: " +
        std::to_string(kBody.size()) + "\r\n\r\n" + kBody;
    (void)!send(sock, kBusy.data(), kBusy.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return false;
  }
  {
    std::lock_guard lock(open_mu_);
    if (stopping_) {
      ::close(sock);
      return false;
    }
    open_.insert(sock);
  }
  fcntl(sock, F_SETFL, fcntl(sock, F_GETFL) | O_NONBLOCK);
  Connection c;
  c.fd = sock;
  c.limits = &limits_;
  c.waiting = waiting_.get();
  t_conn = &c;
  bool ret = Serve(c);
  t_conn = nullptr;
  if (c.ssl) {
    if (ret) SSL_shutdown(c.ssl);
    SSL_free(c.ssl);
  }
  if (c.close && !c.ssl) {
    // The answer went out with the body unread. Closing now would reset
    // the connection, and a reset can destroy the answer before the client
    // reads it: first say we are done, then read and drop what the client
    // is still sending, for a moment, then close.
    ::shutdown(sock, SHUT_WR);
    const auto end = Clock::now() + std::chrono::milliseconds(500);
    char drop[16384];
    for (std::size_t dropped = 0; dropped < (1u << 20) && WaitFor(sock, POLLIN, MsLeft(end, limits_.io_timeout));) {
      const ssize_t n = recv(sock, drop, sizeof drop, 0);
      if (n <= 0) break;
      dropped += static_cast<std::size_t>(n);
    }
  }
  {
    std::lock_guard lock(open_mu_);
    open_.erase(sock);
  }
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  return ret;
}

bool LimitedHttpServer::Serve(Connection& c) {
  // A new connection has the header deadline for its first request's
  // headers, the TLS handshake included.
  c.StartRequest();
  if (!c.Wait(POLLIN)) return false;
  if (tls_) {
    c.ssl = SSL_new(tls_->ctx);
    if (!c.ssl || SSL_set_fd(c.ssl, c.fd) != 1) return false;
    for (;;) {
      ERR_clear_error();
      const int r = SSL_accept(c.ssl);
      if (r == 1) break;
      const int e = SSL_get_error(c.ssl, r);
      if (e != SSL_ERROR_WANT_READ && e != SSL_ERROR_WANT_WRITE) return false;
      if (!c.Wait(e == SSL_ERROR_WANT_READ ? POLLIN : POLLOUT)) return false;
    }
  }
  ConnectionStream strm(c);
  bool ret = false;
  for (std::size_t left = limits_.keep_alive_requests; left > 0; --left) {
    const bool first = left == limits_.keep_alive_requests;  // its first byte is in (above)
    if (!first && !c.Buffered()) {
      // Between requests: the idle allowance, cut short as soon as another
      // connection is waiting for a thread.
      const auto idle_end = Clock::now() + limits_.idle_timeout;
      bool ready = false;
      while (!ready) {
        if (*waiting_ > 0 || Clock::now() >= idle_end) return ret;
        ready = WaitFor(c.fd, POLLIN, std::min(50, MsLeft(idle_end, limits_.idle_timeout)));
        std::lock_guard lock(open_mu_);
        if (stopping_) return ret;
      }
    }
    if (!first) c.StartRequest();
    c.close = false;
    bool closed = false;
    ret = process_request(strm, left == 1, closed, [&c](httplib::Request& req) {
      if (c.ssl) req.ssl = c.ssl;
    });
    // Still in the header phase: the request never reached routing (a
    // malformed request line or header, say); what follows it on the
    // connection cannot be trusted to be a request.
    if (!ret || closed || c.close || c.cut != Cut::kNone || c.phase == Connection::Phase::kHeaders) break;
  }
  return ret;
}

}  // namespace vigil::server
