#include "server/rest_util.h"

#include <charconv>
#include <chrono>
#include <memory>

#include "proto/api_json.h"
#include "server/rest_server.h"
#include "server/server_state.h"

namespace vigil::server {

int HttpStatusOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return 200;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE: return 400;
    case grpc::StatusCode::UNAUTHENTICATED: return 401;
    case grpc::StatusCode::PERMISSION_DENIED: return 403;
    case grpc::StatusCode::NOT_FOUND: return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::ABORTED: return 409;
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return 429;
    case grpc::StatusCode::UNIMPLEMENTED: return 501;
    case grpc::StatusCode::UNAVAILABLE: return 503;
    case grpc::StatusCode::DEADLINE_EXCEEDED: return 504;
    default: return 500;
  }
}

grpc::StatusCode CodeOfHttp(int status) {
  if (status < 400) return grpc::StatusCode::OK;
  switch (status) {
    case 400: return grpc::StatusCode::INVALID_ARGUMENT;
    case 401: return grpc::StatusCode::UNAUTHENTICATED;
    case 403: return grpc::StatusCode::PERMISSION_DENIED;
    case 404: return grpc::StatusCode::NOT_FOUND;
    case 405: return grpc::StatusCode::UNIMPLEMENTED;
    case 408: return grpc::StatusCode::DEADLINE_EXCEEDED;
    case 409: return grpc::StatusCode::FAILED_PRECONDITION;
    case 413:
    case 431: return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case 429: return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case 501: return grpc::StatusCode::UNIMPLEMENTED;
    case 503: return grpc::StatusCode::UNAVAILABLE;
    case 504: return grpc::StatusCode::DEADLINE_EXCEEDED;
    default: return grpc::StatusCode::INTERNAL;
  }
}

std::string FieldOf(const std::string& message) {
  const std::string first = message.substr(0, message.find('\n'));
  const auto colon = first.find(": ");
  if (colon == std::string::npos || colon == 0) return "";
  const std::string f = first.substr(0, colon);
  return f.find(' ') == std::string::npos ? f : "";
}

std::string Dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

void SendError(http::Response& res, grpc::StatusCode code, const std::string& message, int http) {
  res.status = http ? http : HttpStatusOf(code);
  Json e = {{"code", StatusCodeName(code)}, {"http", res.status}, {"message", message}};
  if (const std::string f = FieldOf(message); !f.empty()) e["field"] = f;
  res.set_content(Dump(Json{{"error", e}}), kJsonType);
}

void SendError(http::Response& res, const grpc::Status& st) {
  SendError(res, st.error_code(), st.error_message());
}

void SendJson(http::Response& res, const Json& j, int status) {
  res.status = status;
  res.set_content(Dump(j), kJsonType);
}

void SendSweepError(http::Response& res, std::int64_t id, const Status& s) {
  if (s.code() == Status::Code::kNotFound) {
    return SendError(res, grpc::StatusCode::NOT_FOUND, "id: no sweep " + std::to_string(id));
  }
  SendError(res, ToGrpc(s));
}

bool ParseInt(const std::string& text, const char* field, std::int64_t lo, std::int64_t hi, std::int64_t& out,
              http::Response& res) {
  std::int64_t v = 0;
  const char* end = text.data() + text.size();
  auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end || v < lo || v > hi) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
              std::string(field) + ": '" + text.substr(0, 40) + "' is not an integer in " + std::to_string(lo) +
                  ".." + std::to_string(hi));
    return false;
  }
  out = v;
  return true;
}

bool ParseUint(const std::string& text, const char* field, std::uint64_t& out, http::Response& res) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
              std::string(field) + ": '" + text.substr(0, 40) + "' is not an unsigned 64-bit integer");
    return false;
  }
  out = v;
  return true;
}

bool ParseBool(const std::string& text, const char* field, bool& out, http::Response& res) {
  if (text == "true" || text == "1") {
    out = true;
  } else if (text == "false" || text == "0") {
    out = false;
  } else {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
              std::string(field) + ": '" + text.substr(0, 40) + "' is not true or false");
    return false;
  }
  return true;
}

std::string Event(const char* name, const Json& data) {
  return std::string("event: ") + name + "\ndata: " + Dump(data) + "\n\n";
}

void StreamEvents(ServerState& s, http::Response& res, StreamFollower follow) {
  auto slot = std::make_shared<ServerState::StreamSlot>(s, Api::kRest);
  if (!slot->held()) {
    res.set_header("Retry-After", "1");
    return SendError(res, grpc::StatusCode::RESOURCE_EXHAUSTED, slot->Refusal(), 503);
  }
  res.set_header("Cache-Control", "no-cache");
  // The slot lives as long as the provider, i.e. until the response is
  // done with (the server destroys it with the Response).
  res.set_chunked_content_provider(
      "text/event-stream", [slot, follow = std::move(follow)](std::size_t, http::DataSink& sink) {
        using Clock = std::chrono::steady_clock;
        constexpr auto kKeepAlive = std::chrono::seconds(15);
        auto last_write = Clock::now();
        bool broken = false;
        EventSender send = [&](const std::string& e) {
          last_write = Clock::now();
          if (!sink.write(e.data(), e.size())) broken = true;
          return !broken;
        };
        auto gone = [&] {
          if (broken || LimitedHttpServer::ClientGone()) return true;
          if (Clock::now() - last_write >= kKeepAlive) send(": keep-alive\n\n");
          return broken;
        };
        const grpc::Status st = follow(send, gone);
        if (!st.ok() && !broken) {
          send(Event("error", {{"code", StatusCodeName(st.error_code())}, {"message", st.error_message()}}));
        }
        if (!broken) sink.done();
        return !broken;
      });
}

}  // namespace vigil::server
