// RestApi: vigild's REST/JSON API (docs/API.md), served by LimitedHttpServer
// (server/rest_server.h) on its own port beside gRPC. It is a second front door to the same services,
// not a second implementation: most routes turn the request into the gRPC
// request message, call the service method in-process (under an
// InProcessAdmission: the route has checked the token itself), and turn the
// response or status into JSON, so validation and limits are the gRPC ones.
// Some routes read the store or the caches directly and word their own
// errors (path and query values, the 409s of /telemetry and /replay,
// /results.csv, /healthz; docs/API.md lists them). Errors come as
//   {"error": {"code": "INVALID_ARGUMENT", "http": 400,
//              "message": "/maps/0/map: unknown map 'x'", "field": "/maps/0/map"}}
// Live streams (a sweep's progress, a trial's telemetry) are Server-Sent
// Events over the same loops as the gRPC streams. The routes live in one
// table per resource (server/rest_routes.h); this class owns the HTTP
// server: its limits, the token check, the error shape, and the page's
// static files (--web-root), which need no token.
//
// Each connection holds one thread of a fixed pool while it is open (a
// route blocks, a live stream writes as it goes), so the pool is sized for many pollers and live
// streams at once; LimitedHttpServer (server/rest_server.h) bounds how long
// a slow or idle client may hold one, how many wait, and every body.
#pragma once

#include <memory>
#include <string>
#include <thread>

#include "core/status.h"
#include "server/services.h"

namespace vigil::server {

class LimitedHttpServer;

class RestApi {
 public:
  RestApi(ServerState& state, SweepServiceImpl& sweeps, TrialServiceImpl& trials, WorkerServiceImpl& workers,
          MapServiceImpl& maps);
  ~RestApi();  // Stop()s
  RestApi(const RestApi&) = delete;
  RestApi& operator=(const RestApi&) = delete;

  // Binds `listen` (HOST:PORT; port 0 picks one) and serves on a thread of
  // its own; returns the port bound.
  Result<int> Start(const std::string& listen);
  void Stop();

 private:
  void Routes();

  ServerState& s_;
  SweepServiceImpl& sweeps_;
  TrialServiceImpl& trials_;
  WorkerServiceImpl& workers_;
  MapServiceImpl& maps_;
  std::unique_ptr<LimitedHttpServer> http_;
  std::thread thread_;
};

}  // namespace vigil::server
