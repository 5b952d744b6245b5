// LimitedHttpServer in-process on a loopback port, driven with raw
// sockets: routing and answers on a kept-alive connection, the limits of
// its contract (the header cap and deadline, the body deadline, a full
// queue's 503, a kept-alive connection cut while another waits for the one
// thread), a stream that sees its client gone, and Stop() cutting a live
// stream. Every wait is for a reply or a counter, bounded.
#include "server/rest_server.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "tests/raw_socket.h"

namespace vigil::server {
namespace {

using Clock = std::chrono::steady_clock;
using test_util::Connect;
using test_util::SendAll;
using test_util::StatusOf;

// What arrives on `fd` until it holds `text`, the peer closes, or 10 s.
std::string ReadUntil(int fd, const std::string& text) {
  return test_util::ReadUntil(fd, text, Clock::now() + std::chrono::seconds(10));
}
// Everything until the peer closes (or 10 s).
std::string ReadAll(int fd) { return ReadUntil(fd, "\x01never\x02"); }

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

class RestServerTest : public ::testing::Test {
 protected:
  void Start(HttpLimits limits) {
    server_ = std::make_unique<LimitedHttpServer>(limits);
    server_->Get("/hello", [](const http::Request& req, http::Response& res) {
      res.set_content("hello " + req.get_param_value("who"), "text/plain");
    });
    server_->Post("/echo", [](const http::Request&, http::Response& res, const http::ContentReader& read) {
      std::string body;
      if (!read([&](const char* d, std::size_t n) {
            body.append(d, n);
            return true;
          })) {
        res.status = 400;
        res.set_content("cut " + std::to_string(static_cast<int>(LimitedHttpServer::LastCut())), "text/plain");
        LimitedHttpServer::CloseAfter(res);
        return;
      }
      res.set_content(body, "text/plain");
    });
    // A stream that writes one event, then waits for its client to go, as
    // vigild's event streams do between events.
    server_->Get("/stream", [this](const http::Request&, http::Response& res) {
      res.set_chunked_content_provider("text/event-stream", [this](std::size_t, http::DataSink& sink) {
        if (!sink.write("event: x\n\n", 10)) return false;
        Bump(streams_);
        while (!LimitedHttpServer::ClientGone()) {
          std::unique_lock lock(mu_);
          cv_.wait_for(lock, std::chrono::milliseconds(10));
        }
        Bump(gone_);
        return false;
      });
    });
    server_->set_error_handler([](const http::Request&, http::Response& res) {
      if (!res.body.empty()) return;
      res.set_content("error " + std::to_string(res.status) + " cut " +
                          std::to_string(static_cast<int>(LimitedHttpServer::LastCut())),
                      "text/plain");
    });
    port_ = server_->Bind("127.0.0.1", 0);
    ASSERT_GT(port_, 0);
    thread_ = std::thread([this] { server_->Listen(); });
  }
  void TearDown() override {
    if (server_) server_->Stop();
    if (thread_.joinable()) thread_.join();
  }
  void Bump(int& counter) {
    std::lock_guard lock(mu_);
    ++counter;
    cv_.notify_all();
  }
  bool WaitFor(const int& counter, int want) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, std::chrono::seconds(10), [&] { return counter >= want; });
  }
  int OpenStream() {
    const int fd = Connect(port_);
    SendAll(fd, "GET /stream HTTP/1.1\r\nHost: x\r\n\r\n");
    return fd;
  }

  std::unique_ptr<LimitedHttpServer> server_;
  std::thread thread_;
  int port_ = 0;
  std::mutex mu_;
  std::condition_variable cv_;
  int streams_ = 0, gone_ = 0;  // streams that wrote their event; that saw their client gone
};

TEST_F(RestServerTest, RoutesAnswerOnOneKeptAliveConnection) {
  ASSERT_NO_FATAL_FAILURE(Start({}));
  const int fd = Connect(port_);
  ASSERT_GE(fd, 0);
  SendAll(fd,
          "GET /hello?who=a%20b+c HTTP/1.1\r\nHost: x\r\n\r\n"
          "HEAD /hello HTTP/1.1\r\nHost: x\r\n\r\n"
          "GET /nothing HTTP/1.1\r\nHost: x\r\n\r\n"
          "POST /echo HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n3\r\nabc\r\n2\r\nde\r\n0\r\n\r\n"
          "GET /hello HTTP/1.1\r\nHost: x\r\nAccept-Encoding: gzip\r\nConnection: close\r\n\r\n");
  const std::string in = ReadAll(fd);
  close(fd);
  EXPECT_EQ(Count(in, "HTTP/1.1 200 OK\r\n"), 4) << in;
  EXPECT_NE(in.find("\r\n\r\nhello a b c"), std::string::npos) << in;  // the query decoded
  EXPECT_NE(in.find("HTTP/1.1 404 Not Found\r\n"), std::string::npos) << in;
  EXPECT_NE(in.find("error 404 cut 0"), std::string::npos) << in;  // the error handler's words
  EXPECT_NE(in.find("\r\n\r\nabcde"), std::string::npos) << in;    // the chunked body, decoded
  // HEAD: the length of the GET's body, and no body (the next answer
  // follows the blank line at once).
  EXPECT_NE(in.find("Content-Length: 6\r\n"), std::string::npos) << in;
  EXPECT_NE(in.find("\r\n\r\nHTTP/1.1 404"), std::string::npos) << in;
  // The last answer is gzip (text, and the client takes it), and closes.
  EXPECT_NE(in.find("Content-Encoding: gzip\r\n"), std::string::npos) << in;
  EXPECT_NE(in.find("Connection: close\r\n"), std::string::npos) << in;
}

TEST_F(RestServerTest, HeadersOverTheCapAre431AndLateOnes408) {
  HttpLimits limits;
  limits.header_bytes = 1024;
  limits.header_timeout = std::chrono::milliseconds(200);
  ASSERT_NO_FATAL_FAILURE(Start(limits));
  int fd = Connect(port_);
  SendAll(fd, "GET /hello HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(2000, 'a') + "\r\n\r\n");
  std::string in = ReadAll(fd);
  close(fd);
  EXPECT_EQ(StatusOf(in), 431) << in.substr(0, 300);
  EXPECT_NE(in.find("cut 3"), std::string::npos) << in.substr(0, 300);  // Cut::kHeaderBytes
  // Headers that never end: the deadline, not the client, ends them.
  fd = Connect(port_);
  SendAll(fd, "GET /hello HTTP/1.1\r\nHost: x\r\nX-Slow: a");
  in = ReadAll(fd);
  close(fd);
  EXPECT_EQ(StatusOf(in), 408) << in.substr(0, 300);
  EXPECT_NE(in.find("cut 1"), std::string::npos) << in.substr(0, 300);  // Cut::kHeaderDeadline
  EXPECT_NE(in.find("Connection: close\r\n"), std::string::npos) << in.substr(0, 300);
}

TEST_F(RestServerTest, ABodyThatDoesNotComeInTimeIsCut) {
  HttpLimits limits;
  limits.body_timeout = std::chrono::milliseconds(200);
  ASSERT_NO_FATAL_FAILURE(Start(limits));
  const int fd = Connect(port_);
  SendAll(fd, "POST /echo HTTP/1.1\r\nHost: x\r\nContent-Length: 10\r\n\r\nabc");
  const std::string in = ReadAll(fd);
  close(fd);
  EXPECT_EQ(StatusOf(in), 400) << in;
  EXPECT_NE(in.find("cut 2"), std::string::npos) << in;  // Cut::kBodyDeadline
}

// One thread, a queue of one: a stream holds the thread, the next
// connection waits, the one after is refused at once; once the stream's
// client goes, the waiting one is served.
TEST_F(RestServerTest, AFullQueueIsRefusedWith503AndAWaitingConnectionServedLater) {
  HttpLimits limits;
  limits.threads = 1;
  limits.queue = 1;
  ASSERT_NO_FATAL_FAILURE(Start(limits));
  const int stream = OpenStream();
  ASSERT_TRUE(WaitFor(streams_, 1));
  const int waiting = Connect(port_);
  SendAll(waiting, "GET /hello?who=w HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  const int refused = Connect(port_);  // accepted after `waiting` (the kernel's queue is in order)
  SendAll(refused, "GET /hello HTTP/1.1\r\nHost: x\r\n\r\n");
  const std::string no = ReadAll(refused);
  close(refused);
  EXPECT_EQ(StatusOf(no), 503) << no;
  EXPECT_NE(no.find("too many connections"), std::string::npos) << no;
  close(stream);
  EXPECT_TRUE(WaitFor(gone_, 1)) << "the stream never saw its client go";
  const std::string yes = ReadAll(waiting);
  close(waiting);
  EXPECT_EQ(StatusOf(yes), 200) << yes;
  EXPECT_NE(yes.find("hello w"), std::string::npos) << yes;
}

// One thread: a kept-alive connection idle between requests would hold it
// for the idle timeout (a minute here); it is closed as soon as another
// connection waits, and that one is served.
TEST_F(RestServerTest, AKeptAliveConnectionIsClosedWhileAnotherWaits) {
  HttpLimits limits;
  limits.threads = 1;
  limits.queue = 2;
  limits.idle_timeout = std::chrono::seconds(60);
  ASSERT_NO_FATAL_FAILURE(Start(limits));
  const int kept = Connect(port_);
  SendAll(kept, "GET /hello?who=k HTTP/1.1\r\nHost: x\r\n\r\n");
  const std::string first = ReadUntil(kept, "hello k");
  ASSERT_EQ(StatusOf(first), 200) << first;
  EXPECT_EQ(first.find("Connection: close"), std::string::npos) << first;
  const int next = Connect(port_);
  SendAll(next, "GET /hello?who=n HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  const std::string in = ReadAll(next);
  close(next);
  EXPECT_EQ(StatusOf(in), 200) << in;
  EXPECT_NE(in.find("hello n"), std::string::npos) << in;
  EXPECT_EQ(ReadAll(kept), "") << "the kept-alive connection was not closed";
  close(kept);
}

TEST_F(RestServerTest, StopCutsALiveStream) {
  ASSERT_NO_FATAL_FAILURE(Start({}));
  const int stream = OpenStream();
  ASSERT_TRUE(WaitFor(streams_, 1));
  const std::string head = ReadUntil(stream, "event: x");
  EXPECT_EQ(StatusOf(head), 200) << head;
  EXPECT_NE(head.find("Transfer-Encoding: chunked\r\n"), std::string::npos) << head;
  EXPECT_EQ(head.find("Content-Encoding"), std::string::npos) << "an event stream is never compressed";
  server_->Stop();
  thread_.join();  // Listen returns: every connection is done
  EXPECT_EQ(gone_, 1);
  // No last chunk: the client sees the stream was cut, not ended.
  const std::string rest = ReadAll(stream);
  EXPECT_EQ(rest.find("0\r\n\r\n"), std::string::npos) << rest;
  close(stream);
}

}  // namespace
}  // namespace vigil::server
