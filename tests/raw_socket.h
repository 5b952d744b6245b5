// Raw loopback sockets and /proc readings for the tests that play a
// hostile or broken client (tests/hardening_test.cc, watch_memory_test.cc):
// they send what a well-behaved HTTP library never would, read replies by
// hand, and measure what the server process holds afterwards.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

namespace vigil::test_util {

// A connected TCP socket to 127.0.0.1:port, or -1.
inline int Connect(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd >= 0 && connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) return fd;
  if (fd >= 0) close(fd);
  return -1;
}

inline bool SendAll(int fd, const std::string& bytes) {
  std::size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t n = send(fd, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return false;
    off += static_cast<std::size_t>(n);
  }
  return true;
}

// What arrives on `fd` until it holds `text`, the peer closes, or `end`.
inline std::string ReadUntil(int fd, const std::string& text, std::chrono::steady_clock::time_point end) {
  std::string in;
  char buf[4096];
  while (in.find(text) == std::string::npos && std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 50) <= 0) continue;
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    in.append(buf, static_cast<std::size_t>(n));
  }
  return in;
}

// The status code of a raw HTTP/1.1 reply, or -1.
inline int StatusOf(const std::string& reply) {
  return reply.rfind("HTTP/1.1 ", 0) == 0 ? std::atoi(reply.substr(9, 3).c_str()) : -1;
}

// The resident memory of a process, in bytes (-1 if unreadable).
inline std::int64_t Rss(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atoll(line.c_str() + 6) * 1024;
  }
  return -1;
}

// Whether RSS budgets mean anything in this build. Under a sanitizer
// (VIGIL_SANITIZED: tests/sanitizers/sanitizers.cmake) they do not: ASan
// keeps freed blocks in quarantine, TSan's allocator and shadow pages count
// in VmRSS (a refused chunked body "grew" vigild by 266 MiB under TSan).
// Those tests still run what they are about; only the byte budget is left
// to the main build.
#ifdef VIGIL_SANITIZED
inline constexpr bool kRssBudgetsHold = false;
#else
inline constexpr bool kRssBudgetsHold = true;
#endif

// The same for bounds on a process's CPU seconds: a sanitized vigild spends
// several times the CPU on the same work, so a bound that says "it stopped
// computing" outside a sanitizer says nothing under one. The tests still
// check, by state and log line, that the work stopped.
inline constexpr bool kCpuBoundsHold = kRssBudgetsHold;

}  // namespace vigil::test_util
