// The REST API's routes, one table per resource (docs/API.md):
//
//   SweepRoutes   /api/v1/presets, /api/v1/sweeps[...]: create, expand, get,
//                 list, cancel, progress events, results, CSV, configurations
//   TrialRoutes   /api/v1/sweeps/{id}/trials[...]: the table page, one trial,
//                 live telemetry, replay
//   MapRoutes     /api/v1/maps[...]: list, one map's geometry, rasters
//   WorkerRoutes  /api/v1/workers
//
// RestApi registers every table behind the token check. A route turns the
// request into the gRPC request message and calls the service in-process
// where a gRPC method exists, so that validation and messages are the same.
#pragma once

#include <functional>
#include <memory>

#include "server/http_message.h"

#include <string>
#include <vector>

#include "server/services.h"

namespace vigil::server {

struct RestRoute {
  enum class Method { kGet, kPost };
  Method method;
  std::string pattern;  // a regex matched against the whole decoded path
  std::function<void(const http::Request&, http::Response&)> handler;
};
using RouteTable = std::vector<RestRoute>;

// A route's handler that calls `member` of the `handlers` the table's
// routes share (and keep alive).
template <class Handlers>
std::function<void(const http::Request&, http::Response&)> Handle(
    std::shared_ptr<Handlers> handlers, void (Handlers::*member)(const http::Request&, http::Response&)) {
  return [handlers = std::move(handlers), member](const http::Request& q, http::Response& res) {
    ((*handlers).*member)(q, res);
  };
}

// What routes call: the shared state and the four services.
struct RestContext {
  ServerState& state;
  SweepServiceImpl& sweeps;
  TrialServiceImpl& trials;
  WorkerServiceImpl& workers;
  MapServiceImpl& maps;
};

RouteTable SweepRoutes(RestContext& c);
RouteTable TrialRoutes(RestContext& c);
RouteTable MapRoutes(RestContext& c);
RouteTable WorkerRoutes(RestContext& c);

}  // namespace vigil::server
