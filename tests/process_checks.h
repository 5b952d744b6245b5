// What the process tests check a running service with: a plain HTTP GET on
// loopback (the REST API, /metrics) and a trial table read by its "index"
// column; waiting for a condition is test_util.h's WaitFor.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/trial_table.h"
#include "tests/test_util.h"

namespace vigil::test_util {

// A plain HTTP/1.0 GET on loopback; the body, or "" on any failure.
inline std::string HttpGet(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval tv{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::string response;
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
    const std::string req = "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
    if (send(fd, req.data(), req.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(req.size())) {
      char buf[4096];
      for (ssize_t n; (n = recv(fd, buf, sizeof buf, 0)) > 0;) response.append(buf, static_cast<std::size_t>(n));
    }
  }
  close(fd);
  const std::size_t body = response.find("\r\n\r\n");
  if (response.rfind("HTTP/1.", 0) != 0 || response.find(" 200 ") == std::string::npos || body == std::string::npos) {
    return "";
  }
  return response.substr(body + 4);
}

// A trial table: the header and each record by its "index" column. A
// repeated index or a record without one is listed in `problems`.
struct Table {
  std::string header;
  std::map<long long, std::string> rows;
  std::vector<std::string> problems;
};

inline Table ParseTable(const std::string& csv) {
  Table t;
  std::istringstream in(csv);
  std::string line;
  if (!std::getline(in, t.header)) {
    t.problems.push_back("empty file");
    return t;
  }
  const std::vector<std::string> names = SplitCsvRecord(t.header);
  const auto it = std::find(names.begin(), names.end(), "index");
  if (it == names.end()) {
    t.problems.push_back("no index column in " + t.header);
    return t;
  }
  const std::size_t col = static_cast<std::size_t>(it - names.begin());
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> f = SplitCsvRecord(line);
    if (f.size() <= col) {
      t.problems.push_back("short record: " + line.substr(0, 80));
      continue;
    }
    const long long idx = std::atoll(f[col].c_str());
    if (!t.rows.emplace(idx, line).second) t.problems.push_back("index " + f[col] + " appears twice");
  }
  return t;
}

// "Exactly once, identical to the one-process run": `status` (vigil status
// --format json) says done with `total` results and none failed; the export
// has one line per trial, every index 0..total-1 once, the same header as
// `local`, and each record equal to `local`'s.
inline void ExpectExportIsLocalRun(const nlohmann::json& status, const std::string& exported_text, const Table& local,
                                   int total) {
  EXPECT_EQ(status.value("state", ""), "done") << status.dump();
  EXPECT_EQ(status.value("done", -1), total) << status.dump();
  EXPECT_EQ(status.value("failed", -1), 0) << status.dump();
  const Table exported = ParseTable(exported_text);
  EXPECT_TRUE(exported.problems.empty()) << ::testing::PrintToString(exported.problems);
  EXPECT_EQ(std::count(exported_text.begin(), exported_text.end(), '\n'), total + 1) << "one line per trial";
  ASSERT_EQ(static_cast<int>(exported.rows.size()), total);
  EXPECT_EQ(exported.rows.begin()->first, 0);
  EXPECT_EQ(exported.rows.rbegin()->first, total - 1);
  ASSERT_TRUE(local.problems.empty()) << ::testing::PrintToString(local.problems);
  ASSERT_EQ(local.rows.size(), exported.rows.size());
  EXPECT_EQ(exported.header, local.header);
  int differ = 0;
  for (const auto& [idx, line] : local.rows) {
    auto it = exported.rows.find(idx);
    if (it == exported.rows.end() || it->second != line) {
      if (++differ <= 3) ADD_FAILURE() << "trial " << idx << " differs from the one-process run";
    }
  }
  EXPECT_EQ(differ, 0);
}

}  // namespace vigil::test_util
