// Process: a child process for the service tests — started with
// arguments, its stdout and stderr appended to a log file, killed with any
// signal, waited for. Real vigild and vigil-worker processes, not mocks.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace vigil::test_util {

class Process {
 public:
  Process(const std::vector<std::string>& argv, const std::string& log_path) : log_(log_path) {
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Process() {
    if (running()) {
      Kill(SIGKILL);
      Wait();
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  void Kill(int sig) const { ::kill(pid_, sig); }
  bool running() {
    if (done_) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      done_ = true;
      status_ = status;
      return false;
    }
    return true;
  }
  // Exit code (or 128 + signal); waits at most `seconds`, then -1.
  int Wait(int seconds = 60) {
    if (!WaitFor([&] { return !running(); }, seconds, 20)) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  }
  std::string Log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  // Waits until the log contains `text`; false after `seconds`.
  bool WaitForLog(const std::string& text, int seconds = 30) {
    WaitFor([&] { return Log().find(text) != std::string::npos || !running(); }, seconds, 20);
    return Log().find(text) != std::string::npos;
  }

 private:
  pid_t pid_ = -1;
  std::string log_;
  bool done_ = false;
  int status_ = 0;
};

}  // namespace vigil::test_util
