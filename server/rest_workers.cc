// REST route of the workers vigild knows (docs/API.md, "REST routes").
#include "proto/api_json.h"
#include "server/rest_routes.h"
#include "server/rest_util.h"

namespace vigil::server {

RouteTable WorkerRoutes(RestContext& c) {
  RouteTable t;
  WorkerServiceImpl& workers = c.workers;
  t.push_back({RestRoute::Method::kGet, "/api/v1/workers", [&workers](const http::Request&, http::Response& res) {
                 v1::ListWorkersRequest req;
                 v1::ListWorkersResponse resp;
                 if (grpc::Status st = workers.ListWorkers(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
                 Json list = Json::array();
                 for (const v1::WorkerInfo& w : resp.workers()) list.push_back(WorkerToJson(w));
                 SendJson(res, {{"workers", list}});
               }});
  return t;
}

}  // namespace vigil::server
