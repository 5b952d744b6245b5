#include "proto/telemetry_proto.h"

namespace vigil {

void ToProto(const StepFrame& frame, v1::TelemetryFrame& out) {
  out.Clear();
  out.set_step(frame.step);
  out.set_signal_on(frame.signal_on);
  out.set_found(frame.found);
  out.mutable_robots()->Reserve(static_cast<int>(frame.robots.size()));
  for (const RobotFrame& r : frame.robots) {
    v1::RobotTelemetry* t = out.add_robots();
    t->set_id(r.id);
    t->set_role(RoleName(r.role));
    t->set_mode(ModeName(r.mode));
    t->set_x(r.position.x);
    t->set_y(r.position.y);
    t->set_has_goal(r.has_goal);
    t->set_goal_x(r.goal.x);
    t->set_goal_y(r.goal.y);
    t->set_rssi(r.rssi);
    t->set_has_estimate(r.has_estimate);
    t->set_best_x(r.best_position.x);
    t->set_best_y(r.best_position.y);
    t->set_best_rssi(r.best_rssi);
    t->set_knows_found(r.knows_found);
  }
  out.mutable_node_idleness()->Add(frame.node_idleness.begin(), frame.node_idleness.end());
}

}  // namespace vigil
