// Status and Result: errors as values at module edges.
//
// Every function that reads outside data (a map file, a scenario, a command
// line value) returns a Status or a Result<T> instead of throwing, so callers
// decide how to report the problem and a bad file can never take a process
// down half-way through a load. Messages are written for the person who made
// the file: they start with the file name (and line, where there is one).
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace vigil {

class Status {
 public:
  // kCancelled: the caller gave up (a deadline passed, a client went away)
  // and the call did nothing, or someone asked for the work to stop (a
  // cancelled sweep's trial): not an error of the input, nor a result.
  // kResourceExhausted: a limit the call would pass (too many workers
  // registered); nothing was done, and the same call may pass later.
  enum class Code { kOk, kInvalidArgument, kNotFound, kIoError, kCancelled, kResourceExhausted };

  Status() = default;
  static Status Ok() { return Status(); }
  static Status InvalidArgument(std::string msg) {
    return Status(Code::kInvalidArgument, std::move(msg));
  }
  static Status NotFound(std::string msg) {
    return Status(Code::kNotFound, std::move(msg));
  }
  static Status IoError(std::string msg) {
    return Status(Code::kIoError, std::move(msg));
  }
  static Status Cancelled(std::string msg) {
    return Status(Code::kCancelled, std::move(msg));
  }
  static Status ResourceExhausted(std::string msg) {
    return Status(Code::kResourceExhausted, std::move(msg));
  }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }

  // The same error with `context` put in front ("office.json: " + message).
  Status WithPrefix(const std::string& context) const {
    if (ok()) return *this;
    return Status(code_, context + message_);
  }

 private:
  Status(Code code, std::string msg) : code_(code), message_(std::move(msg)) {}
  Code code_ = Code::kOk;
  std::string message_;
};

// A value or the Status that explains why there is none.
template <typename T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}         // NOLINT: implicit by design
  Result(Status status) : v_(std::move(status)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(v_); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(v_);
  }
  T& value() & { return std::get<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace vigil
