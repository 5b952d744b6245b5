// MapService: the maps on the server's map path, loaded and validated.
#include "server/services.h"

namespace vigil::server {

grpc::Status MapServiceImpl::ListMaps(grpc::ServerContext* ctx, const v1::ListMapsRequest*, v1::ListMapsResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  for (const std::string& name : s_.catalog().ListNames()) {
    v1::MapInfo* m = resp->add_maps();
    m->set_name(name);
    auto b = s_.catalog().Load(name);
    if (!b.ok()) {
      m->set_error(b.status().message());
      continue;
    }
    const MapBundle& bundle = *b.value();
    const OccupancyGrid& g = bundle.grid();
    m->set_description(bundle.description());
    m->set_width_m(g.width() * g.resolution());
    m->set_height_m(g.height() * g.resolution());
    m->set_resolution(g.resolution());
    m->set_nodes(bundle.graph().size());
    int edges = 0;
    for (const PatrolNode& n : bundle.graph().nodes) edges += static_cast<int>(n.edges.size());
    m->set_edges(edges / 2);
    for (const SignalSource& s : bundle.sources()) {
      v1::MapSource* src = m->add_sources();
      src->set_name(s.name);
      src->set_x(s.position.x);
      src->set_y(s.position.y);
      src->set_note(s.note);
    }
  }
  return grpc::Status::OK;
}

}  // namespace vigil::server
