// The pieces every REST route shares: answers and errors in one JSON shape,
// path and query values parsed with an error that names the field, and
// Server-Sent Events. A route that finds bad input answers with SendError
// and returns; nothing it could have changed has been touched by then.
#pragma once

#include <grpcpp/grpcpp.h>
#include "server/http_message.h"

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "core/status.h"

namespace vigil::server {

using Json = nlohmann::json;

inline constexpr const char* kJsonType = "application/json";
inline constexpr std::int64_t kMaxId = INT64_MAX;

// The HTTP status for a gRPC status code (INVALID_ARGUMENT -> 400, ...).
int HttpStatusOf(grpc::StatusCode code);
// The gRPC code a finished HTTP response stands for (for the metrics).
grpc::StatusCode CodeOfHttp(int status);
// The field an error message names: the text before its first ": " when
// that is one word (a JSON path like "/maps/0/map", or "preset"); else "".
std::string FieldOf(const std::string& message);

// JSON text; bytes that are not UTF-8 (a message may echo a client's path
// or query) become U+FFFD instead of an exception.
std::string Dump(const Json& j);

// {"error": {code, http, message, field?}} with the HTTP status of `code`
// (or `http` when given).
void SendError(http::Response& res, grpc::StatusCode code, const std::string& message, int http = 0);
void SendError(http::Response& res, const grpc::Status& st);
void SendJson(http::Response& res, const Json& j, int status = 200);
// A store error about sweep `id` (named "id", as in the path).
void SendSweepError(http::Response& res, std::int64_t id, const Status& s);

// Parse a path or query value; on failure answer 400 naming `field` and
// return false.
bool ParseInt(const std::string& text, const char* field, std::int64_t lo, std::int64_t hi, std::int64_t& out,
              http::Response& res);
bool ParseUint(const std::string& text, const char* field, std::uint64_t& out, http::Response& res);
bool ParseBool(const std::string& text, const char* field, bool& out, http::Response& res);

// One Server-Sent Event: "event: NAME\ndata: JSON\n\n".
std::string Event(const char* name, const Json& data);

// Answers with a Server-Sent Events stream: `follow` sends each event
// through `send` (false once the client has gone) and returns how the
// stream ended; an error ends it with an "error" event {code, message}.
// `gone` says whether the client has closed or reset its connection (it
// also writes an SSE comment, ": keep-alive", every 15 s without events,
// for proxies and to find a peer that vanished without a word); `follow`
// asks it while it has nothing to send. The stream holds a REST stream
// slot (ServerState::StreamSlot) while it is open; without a free one the
// answer is 503 RESOURCE_EXHAUSTED naming --max-streams.
using EventSender = std::function<bool(const std::string& event)>;
using StreamFollower = std::function<grpc::Status(const EventSender& send, const std::function<bool()>& gone)>;
class ServerState;
void StreamEvents(ServerState& s, http::Response& res, StreamFollower follow);

}  // namespace vigil::server
