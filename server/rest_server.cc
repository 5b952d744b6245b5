// The REST port's connection loop. One thread per connection (a
// BoundedPool job) reads a request's header block itself, up to its blank
// line, so that the header deadline and the byte cap are checked between
// reads; Beast's parser then parses it (and, fed from the same buffer, the
// body, piece by piece, when the route asks for it). A request Beast
// refuses is read leniently for the pre-routing handler, so that every
// refusal has the API's error shape. Answers are written by hand: a status
// line, the headers, then the body, its chunks or the provider's bytes.
#include "server/rest_server.h"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <openssl/ssl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <zlib.h>

#include <array>
#include <condition_variable>
#include <utility>  // before Asio: Boost 1.74's awaitable.hpp uses std::exchange without it
#include <boost/asio.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core/buffers_suffix.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http.hpp>
#include <cstring>
#include <limits>
#include <string_view>
#include <thread>

#include "server/bounded_pool.h"

namespace vigil::server {

namespace net = boost::asio;
namespace ssl = boost::asio::ssl;
namespace bhttp = boost::beast::http;
using tcp = net::ip::tcp;
using boost::system::error_code;
using Clock = std::chrono::steady_clock;

// One io_context for the acceptor and every connection's socket, run by
// kIoThreads threads; each socket is on a strand of its own.
struct LimitedHttpServer::Impl {
  net::io_context io;
  tcp::acceptor acceptor{net::make_strand(io)};
  std::mutex stop_mu;
  std::condition_variable stop_cv;
  tcp protocol = tcp::v4();  // the listening socket's, for the connections' sockets
  std::unique_ptr<ssl::context> tls;
  bool tls_ok = true;
};

namespace {

// While other connections wait for a thread, a request still sending its
// headers has this long from its start, not the whole header timeout (a
// slow client must not keep the queue waiting; real headers take one
// packet).
constexpr std::chrono::milliseconds kPressureGrace{1000};
// How often a connection's waits look at the deadline, the queue and Stop().
constexpr std::chrono::milliseconds kSlice{50};
// The threads that run the sockets' operations (the connections' own
// threads wait for them): TLS records are encrypted and decrypted there.
constexpr int kIoThreads = 2;

// The text types httplib compressed and browsers take compressed; never an
// event stream (each event must go out as it comes).
bool Compressible(const std::string& type) {
  if (type.rfind("text/event-stream", 0) == 0) return false;
  return type.rfind("text/", 0) == 0 || type.rfind("application/json", 0) == 0 ||
         type.rfind("image/svg+xml", 0) == 0 || type.rfind("application/javascript", 0) == 0 ||
         type.rfind("application/xml", 0) == 0;
}

// gzip, a piece at a time.
class GzipEncoder {
 public:
  GzipEncoder() { ok_ = deflateInit2(&z_, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK; }
  ~GzipEncoder() {
    if (ok_) deflateEnd(&z_);
  }
  GzipEncoder(const GzipEncoder&) = delete;
  GzipEncoder& operator=(const GzipEncoder&) = delete;
  // Appends the compressed bytes of `data` to `out` (all that is left,
  // with the trailer, when `last`).
  bool Add(const char* data, std::size_t n, bool last, std::string& out) {
    if (!ok_) return false;
    z_.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
    z_.avail_in = static_cast<uInt>(n);
    char buf[16384];
    for (;;) {
      z_.next_out = reinterpret_cast<Bytef*>(buf);
      z_.avail_out = sizeof buf;
      const int r = deflate(&z_, last ? Z_FINISH : Z_NO_FLUSH);
      if (r == Z_STREAM_ERROR) return false;
      out.append(buf, sizeof buf - z_.avail_out);
      if (last ? r == Z_STREAM_END : (z_.avail_out != 0 && z_.avail_in == 0)) return true;
    }
  }

 private:
  z_stream z_{};
  bool ok_ = false;
};

// A gzip or deflate body, decoded as it comes.
class BodyDecoder {
 public:
  BodyDecoder() { ok_ = inflateInit2(&z_, 15 + 32) == Z_OK; }
  ~BodyDecoder() {
    if (ok_) inflateEnd(&z_);
  }
  BodyDecoder(const BodyDecoder&) = delete;
  BodyDecoder& operator=(const BodyDecoder&) = delete;
  // Hands the decoded bytes of `data` to `out`; false on corrupt input or
  // when `out` says stop.
  bool Add(const char* data, std::size_t n, const http::ContentReceiver& out) {
    if (!ok_) return false;
    z_.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
    z_.avail_in = static_cast<uInt>(n);
    char buf[16384];
    while (z_.avail_in > 0 && !ended_) {
      z_.next_out = reinterpret_cast<Bytef*>(buf);
      z_.avail_out = sizeof buf;
      const int r = inflate(&z_, Z_NO_FLUSH);
      if (r != Z_OK && r != Z_STREAM_END) return false;
      ended_ = r == Z_STREAM_END;
      const std::size_t got = sizeof buf - z_.avail_out;
      if (got > 0 && !out(buf, got)) return false;
    }
    return true;
  }
  bool ended() const { return ended_; }

 private:
  z_stream z_{};
  bool ok_ = false, ended_ = false;
};

// A request Beast's parser refuses, read leniently (the request line and
// "Name: value" lines), so that the pre-routing and error handlers can
// word the answer; false when its first line is not METHOD TARGET HTTP/x.
bool ParseLeniently(std::string_view raw, http::Request& req) {
  const auto eol = raw.find("\r\n");
  const std::string_view line = raw.substr(0, eol);
  const auto sp1 = line.find(' ');
  const auto sp2 = line.rfind(' ');
  const bool request_line = sp1 != std::string_view::npos && sp2 > sp1 && line.substr(sp2 + 1).rfind("HTTP/", 0) == 0;
  req.method = std::string(line.substr(0, sp1));
  if (sp1 != std::string_view::npos) {
    std::string_view target = line.substr(sp1 + 1);
    target = target.substr(0, target.rfind(' '));
    const auto q = target.find('?');
    req.path = http::DecodeUrl(std::string(target.substr(0, q)), false);
    if (q != std::string_view::npos) http::ParseQuery(std::string(target.substr(q + 1)), req.params);
  }
  std::size_t at = eol == std::string_view::npos ? raw.size() : eol + 2;
  while (at < raw.size()) {
    auto end = raw.find("\r\n", at);
    if (end == std::string_view::npos) end = raw.size();
    const std::string_view h = raw.substr(at, end - at);
    const auto colon = h.find(':');
    if (colon != std::string_view::npos) {
      std::string_view value = h.substr(colon + 1);
      while (!value.empty() && (value.front() == ' ' || value.front() == '\t')) value.remove_prefix(1);
      req.headers.emplace(std::string(h.substr(0, colon)), std::string(value));
    }
    at = end + 2;
  }
  return request_line;
}

// The request line and headers Beast parsed, as the routes see them.
void CopyHead(const bhttp::request_header<>& h, http::Request& req) {
  req.method = std::string(h.method_string());
  const std::string target(h.target());
  const auto q = target.find('?');
  req.path = http::DecodeUrl(target.substr(0, q), false);
  if (q != std::string::npos) http::ParseQuery(target.substr(q + 1), req.params);
  for (const auto& f : h) req.headers.emplace(std::string(f.name_string()), std::string(f.value()));
}

// A decoder for a body of this Content-Encoding (none for identity);
// false for an encoding the server does not take.
bool DecoderFor(const std::string& encoding, std::unique_ptr<BodyDecoder>& decoder) {
  if (strcasecmp(encoding.c_str(), "gzip") == 0 || strcasecmp(encoding.c_str(), "deflate") == 0) {
    decoder = std::make_unique<BodyDecoder>();
    return true;
  }
  return encoding.empty() || strcasecmp(encoding.c_str(), "identity") == 0;
}

// A request's head, parsed by Beast; its body is read through it later,
// into pieces the reader hands it.
using BodyParser = bhttp::request_parser<bhttp::buffer_body>;

std::string ReasonOf(int status) {
  const auto reason = bhttp::obsolete_reason(bhttp::int_to_status(static_cast<unsigned>(status)));
  return reason.empty() ? "Unknown" : std::string(reason);
}

// gzip for an answer the client takes compressed and whose type is
// worth it: the body is packed here, a chunked stream's chunks as they go
// (with the returned encoder); null when the answer goes as it is.
std::unique_ptr<GzipEncoder> GzipIfTaken(const http::Request& req, http::Response& res) {
  const bool gzip = (!res.body.empty() || res.is_chunked_content_provider_) &&
                    req.get_header_value("Accept-Encoding").find("gzip") != std::string::npos &&
                    Compressible(res.get_header_value("Content-Type"));
  if (!gzip) return nullptr;
  auto encoder = std::make_unique<GzipEncoder>();
  res.set_header("Content-Encoding", "gzip");
  res.set_header("Vary", "Accept-Encoding");
  if (!res.body.empty()) {
    std::string packed;
    if (encoder->Add(res.body.data(), res.body.size(), true, packed)) {
      res.body = std::move(packed);
    } else {
      res.headers.erase("Content-Encoding");
    }
  }
  return encoder;
}

// Content-Length, or chunked for a chunked provider.
void SetFraming(http::Response& res) {
  if (res.is_chunked_content_provider_) {
    res.headers.erase("Content-Length");
    res.set_header("Transfer-Encoding", "chunked");
  } else if (res.content_provider_) {
    res.set_header("Content-Length", std::to_string(res.content_length_));
  } else {
    res.set_header("Content-Length", std::to_string(res.body.size()));
  }
}

// The status line and headers, up to their blank line.
std::string HeadOf(const http::Response& res) {
  std::string head = "HTTP/1.1 " + std::to_string(res.status) + " " + ReasonOf(res.status) + "\r\n";
  for (const auto& [name, value] : res.headers) head += name + ": " + value + "\r\n";
  head += "\r\n";
  return head;
}

bool PendingTls(tcp::socket&) { return false; }
template <class Next>
bool PendingTls(ssl::stream<Next>& s) {
  return SSL_pending(s.native_handle()) > 0;
}

}  // namespace

// One connection: its socket (on a strand of the shared io_context), bytes
// read ahead of the parser, and the phase of the request being read, which
// sets the deadline. Its thread starts each operation on the strand and
// waits for it (Await), so that the route code above it stays blocking.
struct LimitedHttpServer::Connection {
  enum class Phase { kHeaders, kBody, kHandling };
  explicit Connection(net::io_context& io) : socket(net::make_strand(io)) {}
  tcp::socket socket;
  std::mutex mu;
  std::condition_variable cv;
  int fd = -1;
  const HttpLimits* limits = nullptr;
  const BoundedPool* pool = nullptr;
  const std::atomic<bool>* stopping = nullptr;
  boost::beast::flat_buffer buffer;
  Phase phase = Phase::kHeaders;
  Clock::time_point started, deadline = Clock::time_point::max();
  Cut cut = Cut::kNone;
  bool failed = false;  // a write failed: nothing more goes out
  bool plain = false;   // no TLS: the socket is non-blocking (TryRead, Write)

  void StartRequest() {
    phase = Phase::kHeaders;
    started = Clock::now();
    deadline = started + limits->header_timeout;
    cut = Cut::kNone;
  }
  // Whether the deadline in force has passed (and `cut` says which).
  bool Expired() {
    if (phase == Phase::kHandling) return false;
    auto end = deadline;
    if (phase == Phase::kHeaders && pool->waiting() > 0) end = std::min(end, started + kPressureGrace);
    if (Clock::now() < end) return false;
    cut = phase == Phase::kHeaders ? Cut::kHeaderDeadline : Cut::kBodyDeadline;
    return true;
  }
  // Starts `initiate(finish)` on the socket's strand and waits until it
  // has called finish(); the socket's operations are cancelled once
  // `expired()` says so or Stop() has begun.
  template <class Initiate, class Expired>
  void Await(Initiate initiate, Expired expired) {
    std::unique_lock lock(mu);
    bool done = false;
    auto finish = [this, &done] {
      std::lock_guard hold(mu);
      done = true;
      cv.notify_one();
    };
    net::post(socket.get_executor(), [&initiate, finish] { initiate(finish); });
    bool cancelled = false, cancel_ran = false;
    // Until the operation is done and a cancel posted for it has run: the
    // thread may use the socket directly afterwards (TryRead, Write).
    while (!done || (cancelled && !cancel_ran)) {
      cv.wait_for(lock, kSlice);
      if (!done && !cancelled && (stopping->load() || expired())) {
        net::post(socket.get_executor(), [this, &cancel_ran] {
          error_code ignored;
          socket.cancel(ignored);
          std::lock_guard hold(mu);
          cancel_ran = true;
          cv.notify_one();
        });
        cancelled = true;
      }
    }
  }
  // A plain socket is non-blocking and read and written from the
  // connection's thread, which waits on it with poll (Poll): no hand-over
  // to the I/O threads on the way of every request. True when the read
  // completed (`n` bytes, or `ec`).
  bool TryRead(net::mutable_buffer into, std::size_t& n, error_code& ec) {
    n = socket.read_some(into, ec);
    return ec != net::error::would_block && ec != net::error::try_again;
  }
  // Waits until the plain socket has `events`, in slices; false once
  // `expired()` says so or Stop() has begun.
  template <class Expired>
  bool Poll(short events, Expired expired) {
    for (;;) {
      if (stopping->load() || expired()) return false;
      pollfd p{fd, events, 0};
      const int r = ::poll(&p, 1, static_cast<int>(kSlice.count()));
      if (r > 0) return true;
      if (r < 0 && errno != EINTR) return false;
    }
  }
  // Closes the socket on its strand, after whatever was posted there.
  void Close() {
    Await(
        [this](auto finish) {
          error_code ignored;
          socket.close(ignored);
          finish();
        },
        [] { return false; });
  }
  template <class Stream, class Buffers>
  bool Write(Stream& s, const Buffers& buffers) {
    if (failed) return false;
    error_code ec;
    boost::beast::buffers_suffix<Buffers> rest(buffers);
    const auto end = Clock::now() + limits->io_timeout;
    if (plain) {
      while (boost::beast::buffer_bytes(rest) > 0) {
        const std::size_t n = socket.write_some(rest, ec);
        if (ec == net::error::would_block || ec == net::error::try_again) {
          ec = {};
          if (Poll(POLLOUT, [&] { return Clock::now() >= end; })) continue;
          ec = net::error::timed_out;
        }
        if (ec) {
          failed = true;
          return false;
        }
        rest.consume(n);
      }
      return true;
    }
    Await(
        [&](auto finish) {
          net::async_write(s, rest, [&ec, finish](error_code e, std::size_t) {
            ec = e;
            finish();
          });
        },
        [&] { return Clock::now() >= end; });
    if (ec) failed = true;
    return !ec;
  }
  template <class Stream>
  bool Write(Stream& s, std::string_view text) {
    return Write(s, net::buffer(text.data(), text.size()));
  }
  // The bytes read and not yet consumed.
  std::string_view Buffered() const {
    return std::string_view(static_cast<const char*>(buffer.data().data()), buffer.size());
  }

  // Reads the request line and headers, up to their blank line, within
  // the deadline and the byte cap; true when the block is whole and
  // within the cap (`header_end` is where it ends). False when the client
  // stopped, or a limit was reached (`cut` says which).
  template <class Stream>
  bool ReadHeaderBlock(Stream& s, std::size_t& header_end) {
    for (;;) {
      const std::string_view in = Buffered();
      const auto blank = in.find("\r\n\r\n");
      if (blank != std::string_view::npos) {
        header_end = blank + 4;
        if (header_end <= limits->header_bytes) return true;
        cut = Cut::kHeaderBytes;
        return false;
      }
      if (in.size() >= limits->header_bytes) {
        cut = Cut::kHeaderBytes;
        return false;
      }
      // Checked between reads too: bytes that trickle in faster than the
      // waits in ReadHeaderBytes look would otherwise never reach the
      // deadline.
      if (Expired()) return false;
      if (!ReadHeaderBytes(s, buffer.prepare(std::min<std::size_t>(8192, limits->header_bytes + 4 - in.size())))) {
        return false;
      }
    }
  }
  // One read (or one wait, on a plain socket) toward the header block;
  // false when reading must stop.
  template <class Stream>
  bool ReadHeaderBytes(Stream& s, net::mutable_buffer space) {
    error_code ec;
    std::size_t n = 0;
    if (plain) {
      if (TryRead(space, n, ec)) {
        buffer.commit(n);
        return !ec;
      }
      return Poll(POLLIN, [&] { return Expired(); });
    }
    Await(
        [&](auto finish) {
          s.async_read_some(space, [&ec, &n, finish](error_code e, std::size_t k) {
            ec = e;
            n = k;
            finish();
          });
        },
        [&] { return Expired(); });
    buffer.commit(n);
    return !ec && cut == Cut::kNone;
  }
  // Hands Beast's parser the header block (when it is whole); true when
  // Beast takes it.
  bool ParseHead(BodyParser& parser, bool got_header, std::size_t header_end) {
    parser.header_limit(static_cast<std::uint32_t>(limits->header_bytes));
    parser.body_limit(std::numeric_limits<std::uint64_t>::max());
    if (!got_header) return false;
    error_code ec;
    parser.put(net::buffer(buffer.data().data(), header_end), ec);
    return !ec && parser.is_header_done();
  }

  // The body of `req` to `receiver`, decoded, within the body deadline
  // and the raw byte budget; false when it is cut off or corrupt, or
  // `receiver` says stop.
  template <class Stream>
  bool ReadBody(Stream& s, BodyParser& parser, const http::Request& req, const http::ContentReceiver& receiver) {
    if (parser.is_done()) return true;
    if (strcasecmp(req.get_header_value("Expect").c_str(), "100-continue") == 0 &&
        !Write(s, std::string_view("HTTP/1.1 100 Continue\r\n\r\n"))) {
      return false;
    }
    std::unique_ptr<BodyDecoder> decoder;
    if (!DecoderFor(req.get_header_value("Content-Encoding"), decoder)) return false;
    const std::size_t budget = req.has_header("Content-Length") ? std::numeric_limits<std::size_t>::max()
                                                                 : 2 * limits->body_bytes + (64 << 10);
    phase = Phase::kBody;
    deadline = Clock::now() + limits->body_timeout;
    const bool ok = ReadBodyPieces(s, parser, budget, decoder.get(), receiver) && (!decoder || decoder->ended());
    phase = Phase::kHandling;
    return ok;
  }
  // The body's pieces as they come, `budget` raw bytes at most.
  template <class Stream>
  bool ReadBodyPieces(Stream& s, BodyParser& parser, std::size_t budget, BodyDecoder* decoder,
                      const http::ContentReceiver& receiver) {
    std::size_t raw = 0;
    char piece[16384];
    while (!parser.is_done()) {
      if (Expired()) return false;
      parser.get().body().data = piece;
      parser.get().body().size = sizeof piece;
      error_code ec;
      std::size_t n = 0;
      Await(
          [&](auto finish) {
            bhttp::async_read(s, buffer, parser, [&ec, &n, finish](error_code e, std::size_t k) {
              ec = e;
              n = k;
              finish();
            });
          },
          [&] { return Expired(); });
      if (ec == bhttp::error::need_buffer) ec = {};
      raw += n;
      if (cut == Cut::kNone && raw > budget) cut = Cut::kBodyBytes;
      if (ec || cut != Cut::kNone) return false;
      const std::size_t got = sizeof piece - parser.get().body().size;
      if (got > 0 && !(decoder ? decoder->Add(piece, got, receiver) : receiver(piece, got))) return false;
    }
    return true;
  }

  // The answer went out with the body unread. Closing now would reset the
  // connection, and a reset can destroy the answer before the client
  // reads it: first say we are done, then read and drop what the client
  // is still sending, for a moment (the caller then closes).
  void DrainBeforeClose() {
    ::shutdown(fd, SHUT_WR);
    const auto end = Clock::now() + std::chrono::milliseconds(500);
    char drop[16384];
    for (std::size_t dropped = 0; dropped < (1u << 20) && Clock::now() < end;) {
      pollfd p{fd, POLLIN, 0};
      const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
      if (poll(&p, 1, static_cast<int>(std::max<long>(1, ms))) <= 0) break;
      const ssize_t n = recv(fd, drop, sizeof drop, MSG_DONTWAIT);
      if (n <= 0) break;
      dropped += static_cast<std::size_t>(n);
    }
  }

  // A provider's body of res.content_length_ bytes, as it writes it; a
  // provider that fails or stops short leaves the connection failed (the
  // client sees fewer bytes than it was told).
  template <class Stream>
  void WriteProvided(Stream& s, http::Response& res) {
    std::size_t offset = 0;
    bool finished = false;
    http::DataSink sink;
    sink.write = [&](const char* data, std::size_t n) {
      if (!Write(s, net::buffer(data, n))) return false;
      offset += n;
      return true;
    };
    sink.done = [&] { finished = true; };
    while (offset < res.content_length_ && !finished && !stopping->load()) {
      if (!res.content_provider_(offset, res.content_length_ - offset, sink) || failed) {
        failed = true;
        break;
      }
    }
  }
  // A chunked provider's body, one chunk per write (gzipped by `encoder`
  // when there is one), then the last chunk; a provider that fails or
  // never says done leaves the connection failed, with no last chunk (the
  // client sees the body is not whole).
  template <class Stream>
  void WriteChunked(Stream& s, http::Response& res, GzipEncoder* encoder) {
    std::size_t offset = 0;
    bool finished = false;
    http::DataSink sink;
    std::string packed;
    sink.write = [&](const char* data, std::size_t n) {
      offset += n;
      if (!encoder) return WriteChunk(s, data, n);
      packed.clear();
      return encoder->Add(data, n, false, packed) && WriteChunk(s, packed.data(), packed.size());
    };
    sink.done = [&] {
      if (finished) return;
      finished = true;
      if (encoder) {
        packed.clear();
        if (!encoder->Add("", 0, true, packed) || !WriteChunk(s, packed.data(), packed.size())) return;
      }
      Write(s, std::string_view("0\r\n\r\n"));
    };
    while (!finished && !stopping->load()) {
      if (!res.content_provider_(offset, 0, sink) || failed) {
        failed = true;
        break;
      }
    }
    if (!finished) failed = true;
  }
  // One chunk of `n` bytes (none for an empty piece).
  template <class Stream>
  bool WriteChunk(Stream& s, const char* data, std::size_t n) {
    if (n == 0) return !failed;
    char size[24];
    const int len = std::snprintf(size, sizeof size, "%zx\r\n", n);
    const std::array<net::const_buffer, 3> out = {net::buffer(size, static_cast<std::size_t>(len)),
                                                  net::buffer(data, n), net::buffer("\r\n", 2)};
    return Write(s, out);
  }
};

namespace {
thread_local LimitedHttpServer::Connection* t_conn = nullptr;
}  // namespace

LimitedHttpServer::LimitedHttpServer(HttpLimits limits, const std::string& tls_cert, const std::string& tls_key)
    : limits_(limits), impl_(std::make_unique<Impl>()) {
  if (!tls_cert.empty()) {
    try {
      impl_->tls = std::make_unique<ssl::context>(ssl::context::tls_server);
      SSL_CTX_set_min_proto_version(impl_->tls->native_handle(), TLS1_2_VERSION);
      impl_->tls->use_certificate_chain_file(tls_cert);
      impl_->tls->use_private_key_file(tls_key, ssl::context::pem);
      impl_->tls_ok = SSL_CTX_check_private_key(impl_->tls->native_handle()) == 1;
    } catch (const std::exception&) {
      impl_->tls_ok = false;
    }
  }
}

LimitedHttpServer::~LimitedHttpServer() {
  Stop();
  if (pool_) pool_->Shutdown();
}

bool LimitedHttpServer::is_valid() const { return impl_->tls_ok; }

void LimitedHttpServer::Get(const std::string& pattern, Handler handler) {
  routes_.push_back({"GET", std::regex(pattern), std::move(handler), nullptr});
}

void LimitedHttpServer::Post(const std::string& pattern, HandlerWithContentReader handler) {
  routes_.push_back({"POST", std::regex(pattern), nullptr, std::move(handler)});
}

int LimitedHttpServer::Bind(const std::string& host, int port) {
  try {
    net::ip::tcp::resolver resolver(impl_->io);
    const auto results = resolver.resolve(host, std::to_string(port), net::ip::resolver_base::passive);
    for (const auto& entry : results) {
      error_code ec;
      tcp::acceptor& a = impl_->acceptor;
      a.open(entry.endpoint().protocol(), ec);
      if (ec) continue;
      // Only SO_REUSEADDR (a restart may bind while old connections are in
      // TIME_WAIT); SO_REUSEPORT would let a second vigild share the port.
      a.set_option(tcp::acceptor::reuse_address(true), ec);
      a.bind(entry.endpoint(), ec);
      if (!ec) a.listen(net::socket_base::max_listen_connections, ec);
      if (!ec) {
        impl_->protocol = entry.endpoint().protocol();
        return a.local_endpoint().port();
      }
      a.close(ec);
    }
  } catch (const std::exception&) {
  }
  return -1;
}

void LimitedHttpServer::Listen() {
  pool_ = std::make_unique<BoundedPool>(static_cast<int>(limits_.threads), limits_.queue);
  tcp::acceptor& a = impl_->acceptor;
  std::function<void()> accept_next = [&] {
    a.async_accept([&](error_code ec, tcp::socket sock) {
      if (stopping_ || !a.is_open()) return;
      if (!ec) {
        const int fd = sock.release();
        // Responses go out as few writes as can be, but a stream's events
        // must not wait for Nagle and the client's delayed ACK.
        const int yes = 1;
        setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
        // The job owns the socket: a job dropped unrun (Shutdown) closes it.
        auto owned = std::shared_ptr<int>(new int(fd), [](int* p) {
          if (*p >= 0) ::close(*p);
          delete p;
        });
        if (!pool_->Submit([this, owned] {
              const int f = *owned;
              *owned = -1;
              ServeSocket(f);
            })) {
          *owned = -1;
          Refuse(fd);
        }
      } else if (ec != net::error::operation_aborted) {
        // Out of file descriptors, say: a moment before the next try.
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      accept_next();
    });
  };
  auto work = net::make_work_guard(impl_->io);
  std::vector<std::thread> io_threads;
  for (int i = 0; i < kIoThreads; ++i) io_threads.emplace_back([this] { impl_->io.run(); });
  if (a.is_open()) net::post(a.get_executor(), accept_next);
  {
    std::unique_lock lock(impl_->stop_mu);
    impl_->stop_cv.wait(lock, [&] { return stopping_.load(); });
  }
  net::post(a.get_executor(), [&a] {
    error_code ignored;
    a.close(ignored);
  });
  // The connections end (Stop() cut them) while the I/O threads still run
  // their sockets' last operations.
  pool_->Shutdown();
  work.reset();
  for (std::thread& t : io_threads) t.join();
}

void LimitedHttpServer::Stop() {
  if (stopping_.exchange(true)) return;
  {
    std::lock_guard lock(open_mu_);
    for (int fd : open_) ::shutdown(fd, SHUT_RDWR);
  }
  std::lock_guard lock(impl_->stop_mu);
  impl_->stop_cv.notify_all();
}

void LimitedHttpServer::Refuse(int fd) {
  // The queue is full: say so and close, without waiting for anything.
  static const std::string kBody =
      R"({"error": {"code": "UNAVAILABLE", "http": 503, "message": "server busy: too many connections"}})";
  static const std::string kBusy =
      "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nConnection: close\r\n"
      "Retry-After: 1\r\nX-Content-Type-Options: nosniff\r\nContent-Length: " +
      std::to_string(kBody.size()) + "\r\n\r\n" + kBody;
  (void)!send(fd, kBusy.data(), kBusy.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::shutdown(fd, SHUT_RDWR);
  ::close(fd);
}

void LimitedHttpServer::CloseAfter(http::Response& res) { res.set_header("Connection", "close"); }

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

void LimitedHttpServer::ServeSocket(int fd) {
  {
    std::lock_guard lock(open_mu_);
    if (stopping_) {
      ::close(fd);
      return;
    }
    open_.insert(fd);
  }
  {
    Connection c(impl_->io);
    c.fd = fd;
    c.limits = &limits_;
    c.pool = pool_.get();
    c.stopping = &stopping_;
    error_code ec;
    c.socket.assign(impl_->protocol, fd, ec);  // the socket owns the fd from here on
    t_conn = &c;
    try {
      // A new connection has the header deadline for its first request's
      // headers, the TLS handshake included.
      c.StartRequest();
      if (impl_->tls) {
        ssl::stream<tcp::socket&> tls(c.socket, *impl_->tls);
        error_code hs;
        c.Await(
            [&](auto finish) {
              tls.async_handshake(ssl::stream_base::server, [&hs, finish](error_code e) {
                hs = e;
                finish();
              });
            },
            [&] { return c.Expired(); });
        if (!hs) Serve(c, tls);
      } else {
        c.plain = true;
        c.socket.non_blocking(true, ec);
        Serve(c, c.socket);
      }
    } catch (const std::exception&) {
      // A handler's or a provider's exception past the exception handler:
      // the connection is dropped, the server goes on.
    }
    t_conn = nullptr;
    {
      std::lock_guard lock(open_mu_);
      open_.erase(fd);
    }
    ::shutdown(fd, SHUT_RDWR);
    c.Close();
  }
}

template <class Stream>
void LimitedHttpServer::Serve(Connection& c, Stream& s) {
  for (std::size_t left = limits_.keep_alive_requests; left > 0; --left) {
    if (left != limits_.keep_alive_requests) {
      // Between requests: the idle allowance, cut short as soon as another
      // connection is waiting for a thread.
      if (c.buffer.size() == 0 && !PendingTls(s)) {
        const auto idle_end = Clock::now() + limits_.idle_timeout;
        bool idle = false;
        if (c.plain) {
          if (!c.Poll(POLLIN, [&] { return pool_->waiting() > 0 || Clock::now() >= idle_end; })) return;
        } else {
          error_code ec;
          c.Await(
              [&](auto finish) {
                c.socket.async_wait(tcp::socket::wait_read, [&ec, finish](error_code e) {
                  ec = e;
                  finish();
                });
              },
              [&] { return idle = pool_->waiting() > 0 || Clock::now() >= idle_end; });
          if (ec || idle || stopping_) return;
        }
      }
      c.StartRequest();
    }
    if (!ServeRequest(c, s, left - 1)) return;
  }
}

template <class Stream>
bool LimitedHttpServer::ServeRequest(Connection& c, Stream& s, std::size_t left) {
  std::size_t header_end = 0;
  const bool got_header = c.ReadHeaderBlock(s, header_end);
  BodyParser parser;
  if (!c.ParseHead(parser, got_header, header_end)) {
    AnswerUnparsed(c, s, got_header, header_end);
    return false;
  }
  c.buffer.consume(header_end);
  http::Request req;
  http::Response res;
  CopyHead(parser.get(), req);
  c.phase = Connection::Phase::kHandling;
  // The body, read only when the route asks for it (after its token
  // check), and only once.
  bool body_read = false;
  const http::ContentReader reader = [&](const http::ContentReceiver& receiver) -> bool {
    if (body_read) return false;
    body_read = true;
    return c.ReadBody(s, parser, req, receiver);
  };
  Dispatch(req, res, reader);
  // What is left of a body nobody read would be taken for the next request.
  const bool unread = !parser.is_done();
  const bool close = left == 0 || unread || !parser.keep_alive() || stopping_ || c.cut != Cut::kNone ||
                     strcasecmp(res.get_header_value("Connection").c_str(), "close") == 0;
  Respond(c, s, req, res, close, left);
  if (close && unread && !c.failed && !PendingTls(s) && std::is_same_v<Stream, tcp::socket>) c.DrainBeforeClose();
  return !close && !c.failed;
}

template <class Stream>
void LimitedHttpServer::AnswerUnparsed(Connection& c, Stream& s, bool got_header, std::size_t header_end) {
  // Nothing came (a new connection that sent nothing, a closed one), or
  // it was cut off before its headers were whole with no limit of ours
  // to blame: closed without an answer.
  if (c.buffer.size() == 0 || (!got_header && c.cut == Cut::kNone)) return;
  http::Request req;
  http::Response res;
  const std::string_view raw = c.Buffered().substr(0, got_header ? header_end : c.buffer.size());
  const bool request_line = ParseLeniently(raw, req);
  res.status = c.cut == Cut::kHeaderDeadline ? 408 : c.cut == Cut::kHeaderBytes ? 431 : 400;
  // A request Beast refuses (a control character in its target, a
  // Content-Length that is not a number) is the pre-routing handler's to
  // word, as any other.
  if (got_header && request_line && pre_routing_) {
    try {
      pre_routing_(req, res);
    } catch (const std::exception&) {
    }
  }
  CloseAfter(res);
  Respond(c, s, req, res, true, 0);
}

void LimitedHttpServer::Dispatch(http::Request& req, http::Response& res, const http::ContentReader& reader) {
  try {
    if (pre_routing_ && pre_routing_(req, res) == Routing::kHandled) {
      if (res.status == -1) res.status = 200;
      return;
    }
    const std::string method = req.method == "HEAD" ? "GET" : req.method;
    for (Route& r : routes_) {
      if (r.method != method || !std::regex_match(req.path, req.matches, r.pattern)) continue;
      if (r.reader_handler) {
        r.reader_handler(req, res, reader);
      } else {
        r.handler(req, res);
      }
      if (res.status == -1) res.status = 200;
      return;
    }
    if (res.status == -1) res.status = 404;
  } catch (...) {
    if (exception_handler_) {
      exception_handler_(req, res, std::current_exception());
    } else {
      res.status = 500;
    }
  }
}

template <class Stream>
void LimitedHttpServer::Respond(Connection& c, Stream& s, const http::Request& req, http::Response& res,
                                bool close, std::size_t left) {
  if (res.status >= 400 && error_handler_) error_handler_(req, res);
  SetConnectionHeaders(req, res, close, left);
  std::unique_ptr<GzipEncoder> encoder = GzipIfTaken(req, res);
  SetFraming(res);
  const std::string head = HeadOf(res);
  c.phase = Connection::Phase::kHandling;
  const bool head_only = req.method == "HEAD";
  if (head_only || !res.content_provider_) {
    const std::array<net::const_buffer, 2> out = {net::buffer(head),
                                                  net::buffer(res.body.data(), head_only ? 0 : res.body.size())};
    c.Write(s, out);
  } else if (c.Write(s, std::string_view(head))) {
    if (res.is_chunked_content_provider_) {
      c.WriteChunked(s, res, encoder.get());
    } else {
      c.WriteProvided(s, res);
    }
  }
  if (logger_) logger_(req, res);
}

void LimitedHttpServer::SetConnectionHeaders(const http::Request& req, http::Response& res, bool close,
                                             std::size_t left) const {
  for (const auto& [name, value] : default_headers_) {
    if (!res.has_header(name)) res.headers.emplace(name, value);
  }
  if (close) {
    res.set_header("Connection", "close");
  } else {
    res.headers.erase("Connection");
    res.set_header("Keep-Alive", "timeout=" + std::to_string(limits_.idle_timeout.count() / 1000) +
                                     ", max=" + std::to_string(left));
  }
  if (req.method == "HEAD" && !res.has_header("Accept-Ranges")) res.set_header("Accept-Ranges", "bytes");
  const bool has_content = !res.body.empty() || res.content_provider_ != nullptr;
  if (has_content && !res.has_header("Content-Type")) res.set_header("Content-Type", "text/plain");
}

}  // namespace vigil::server
