// REST routes of maps: the list, one map's geometry, and its pictures for
// the page, and the patrol strategies a map's patrol_support speaks of — the occupancy grid and a source's signal map as PNG, one pixel
// per cell, made once per map (or map and source) and kept.
#include <mutex>

#include "catalog/map_catalog.h"
#include "core/patrol_strategy.h"
#include "core/role_policy.h"
#include "core/trial_params.h"
#include "proto/api_json.h"
#include "report/raster.h"
#include "server/rest_routes.h"
#include "server/rest_util.h"

namespace vigil::server {
namespace {

using http::Request;
using http::Response;
using M = RestRoute::Method;

// PNG bytes by key; a picture is a few kB to a few hundred kB, and there is
// one per map and source on the server's path.
class PngCache {
 public:
  std::shared_ptr<const std::string> Find(const std::string& key) {
    std::lock_guard lock(mu_);
    auto it = pngs_.find(key);
    return it == pngs_.end() ? nullptr : it->second;
  }
  std::shared_ptr<const std::string> Put(const std::string& key, std::string png) {
    std::lock_guard lock(mu_);
    return pngs_.try_emplace(key, std::make_shared<const std::string>(std::move(png))).first->second;
  }

 private:
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<const std::string>> pngs_;
};

// The map named by the path, or false after a 400 or 404 naming "name".
bool MapOfPath(ServerState& s, const std::string& name, Response& res, std::shared_ptr<const MapBundle>& out) {
  if (!IsValidMapName(name)) {
    SendError(res, grpc::StatusCode::INVALID_ARGUMENT,
              "name: '" + name.substr(0, 64) + "' is not a map name (letters, digits, '_', '.', '-')");
    return false;
  }
  auto b = s.Map(name);
  if (!b.ok()) {
    if (b.status().code() == Status::Code::kNotFound) {
      SendError(res, grpc::StatusCode::NOT_FOUND, "name: no map '" + name + "' on the server's map path");
    } else {
      SendError(res, ToGrpc(b.status()));
    }
    return false;
  }
  out = b.value();
  return true;
}

void SendPng(Response& res, const std::shared_ptr<const std::string>& png) {
  res.set_header("Cache-Control", "private, max-age=300");
  res.set_content(*png, "image/png");
}

}  // namespace

RouteTable MapRoutes(RestContext& c) {
  RouteTable t;
  ServerState& s = c.state;
  MapServiceImpl& maps = c.maps;
  auto pngs = std::make_shared<PngCache>();

  t.push_back({M::kGet, "/api/v1/maps", [&maps](const Request&, Response& res) {
                 v1::ListMapsRequest req;
                 v1::ListMapsResponse resp;
                 if (grpc::Status st = maps.ListMaps(nullptr, &req, &resp); !st.ok()) return SendError(res, st);
                 Json list = Json::array();
                 for (const v1::MapInfo& m : resp.maps()) list.push_back(MapToJson(m));
                 SendJson(res, {{"maps", list}});
               }});

  // The registered patrol strategies, in registry order: the values of a
  // sweep's "patrol" axis (the maps list says which a map supports).
  t.push_back({M::kGet, "/api/v1/patrol-strategies", [](const Request&, Response& res) {
                 Json list = Json::array();
                 for (const std::string& name : PatrolStrategyList()) list.push_back(name);
                 SendJson(res, {{"strategies", list}});
               }});

  // The registered role policies, in registry order: the values of a
  // sweep's "roles" axis, each with its own parameters (name, default,
  // what it means).
  t.push_back({M::kGet, "/api/v1/role-policies", [](const Request&, Response& res) {
                 Json list = Json::array();
                 const std::string names = RolePolicyNames();
                 const TrialParams defaults;
                 for (std::size_t at = 0; at < names.size();) {
                   const std::size_t comma = std::min(names.find(", ", at), names.size());
                   const std::string name = names.substr(at, comma - at);
                   at = comma + 2;
                   const RolePolicy* policy = FindRolePolicy(name);
                   if (!policy) continue;
                   Json params = Json::array();
                   for (const char* p : policy->params()) {
                     std::string help;
                     for (const ParamInfo& info : TrialParamInfo()) {
                       if (std::string_view(info.name) == p) help = info.help;
                     }
                     params.push_back({{"name", p}, {"default", FormatTrialParam(defaults, p)}, {"help", help}});
                   }
                   list.push_back({{"name", name}, {"params", std::move(params)}});
                 }
                 SendJson(res, {{"policies", list}});
               }});

  // The geometry the page draws: grid size and origin, nodes, edges, sources.
  t.push_back({M::kGet, R"(/api/v1/maps/([^/]+))", [&s](const Request& q, Response& res) {
                 std::shared_ptr<const MapBundle> b;
                 if (!MapOfPath(s, q.matches[1], res, b)) return;
                 const OccupancyGrid& g = b->grid();
                 Json nodes = Json::array(), edges = Json::array(), sources = Json::array();
                 for (const PatrolNode& n : b->graph().nodes) {
                   nodes.push_back({{"id", n.id}, {"x", n.position.x}, {"y", n.position.y}});
                   for (const PatrolEdge& e : n.edges) {
                     if (n.id < e.to) edges.push_back({n.id, e.to});
                   }
                 }
                 for (const SignalSource& src : b->sources()) {
                   sources.push_back({{"name", src.name}, {"x", src.position.x}, {"y", src.position.y}, {"note", src.note}});
                 }
                 const HeatmapScale scale;
                 SendJson(res, {{"map",
                                 {{"name", b->name()},
                                  {"description", b->description()},
                                  {"width", g.width()},
                                  {"height", g.height()},
                                  {"resolution", g.resolution()},
                                  {"origin_x", g.origin().x},
                                  {"origin_y", g.origin().y},
                                  {"width_m", g.width() * g.resolution()},
                                  {"height_m", g.height() * g.resolution()},
                                  {"nodes", nodes},
                                  {"edges", edges},
                                  {"sources", sources},
                                  {"signal_scale", {{"lo_dbm", scale.lo_dbm}, {"hi_dbm", scale.hi_dbm}}}}}});
               }});

  t.push_back({M::kGet, R"(/api/v1/maps/([^/]+)/occupancy\.png)", [&s, pngs](const Request& q, Response& res) {
                 std::shared_ptr<const MapBundle> b;
                 if (!MapOfPath(s, q.matches[1], res, b)) return;
                 const std::string key = "occupancy/" + b->name();
                 auto png = pngs->Find(key);
                 if (!png) {
                   auto bytes = EncodePng(OccupancyRaster(b->grid()));
                   if (!bytes.ok()) return SendError(res, grpc::StatusCode::INTERNAL, bytes.status().message());
                   png = pngs->Put(key, std::move(bytes.value()));
                 }
                 SendPng(res, png);
               }});

  // A source's signal map as an overlay: free cells coloured on the fixed
  // scale, walls transparent. The default signal model (docs/MODEL.md).
  t.push_back({M::kGet, R"(/api/v1/maps/([^/]+)/signal\.png)", [&s, pngs](const Request& q, Response& res) {
                 std::shared_ptr<const MapBundle> b;
                 if (!MapOfPath(s, q.matches[1], res, b)) return;
                 if (b->sources().empty()) {
                   return SendError(res, grpc::StatusCode::NOT_FOUND, "source: map '" + b->name() + "' has no named sources");
                 }
                 std::string source = q.has_param("source") ? q.get_param_value("source") : b->sources().front().name;
                 if (!b->FindSource(source)) {
                   std::string known;
                   for (const SignalSource& src : b->sources()) known += (known.empty() ? "" : ", ") + src.name;
                   return SendError(res, grpc::StatusCode::NOT_FOUND, "source: map '" + b->name() + "' has no source '" +
                                                                          source.substr(0, 64) + "' (known: " + known + ")");
                 }
                 const std::string key = "signal/" + b->name() + "/" + source;
                 auto png = pngs->Find(key);
                 if (!png) {
                   TrialParams p;
                   p.map = b->name();
                   p.source = source;
                   auto world = s.worlds().Get(p);
                   if (!world.ok()) return SendError(res, ToGrpc(world.status()));
                   auto bytes = EncodePng(SignalRaster(world.value()->signal(), b->grid(), HeatmapScale{}, true));
                   if (!bytes.ok()) return SendError(res, grpc::StatusCode::INTERNAL, bytes.status().message());
                   png = pngs->Put(key, std::move(bytes.value()));
                 }
                 SendPng(res, png);
               }});
  return t;
}

}  // namespace vigil::server
