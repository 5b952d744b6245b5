#include "client/telemetry_writer.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <initializer_list>

namespace vigil {
namespace {

void Num(std::string& out, double v, bool csv) {
  if (!std::isfinite(v)) {
    if (!csv) out += "null";
    return;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);  // sub-millimetre for positions
  out += buf;
}

// [a,b,...] when `present`, else null.
void Array(std::string& out, bool present, std::initializer_list<double> values) {
  if (!present) {
    out += "null";
    return;
  }
  out += '[';
  bool first = true;
  for (double v : values) {
    if (!first) out += ',';
    first = false;
    Num(out, v, false);
  }
  out += ']';
}

}  // namespace

Result<std::unique_ptr<TelemetryFileWriter>> TelemetryFileWriter::Open(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Status::IoError("--telemetry " + path + ": cannot write: " + std::strerror(errno));
  const bool csv = path.size() >= 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
  std::unique_ptr<TelemetryFileWriter> w(new TelemetryFileWriter(f, path, csv));
  if (csv) {
    std::fputs("step,robot,role,mode,x,y,goal_x,goal_y,rssi,best_x,best_y,best_rssi,knows_found,"
               "signal_on,found,mean_idleness\n",
               f);
  }
  return w;
}

TelemetryFileWriter::~TelemetryFileWriter() {
  if (f_) std::fclose(f_);
}

void TelemetryFileWriter::OnStep(const StepFrame& frame) {
  line_.clear();
  if (csv_) {
    double mean = 0;
    for (double v : frame.node_idleness) mean += v;
    if (!frame.node_idleness.empty()) mean /= frame.node_idleness.size();
    for (const RobotFrame& r : frame.robots) {
      line_ += std::to_string(frame.step) + "," + std::to_string(r.id) + "," + RoleName(r.role) + "," +
               ModeName(r.mode) + ",";
      Num(line_, r.position.x, true);
      line_ += ',';
      Num(line_, r.position.y, true);
      line_ += ',';
      if (r.has_goal) Num(line_, r.goal.x, true);
      line_ += ',';
      if (r.has_goal) Num(line_, r.goal.y, true);
      line_ += ',';
      Num(line_, r.rssi, true);
      line_ += ',';
      if (r.has_estimate) Num(line_, r.best_position.x, true);
      line_ += ',';
      if (r.has_estimate) Num(line_, r.best_position.y, true);
      line_ += ',';
      Num(line_, r.best_rssi, true);
      line_ += r.knows_found ? ",true," : ",false,";
      line_ += frame.signal_on ? "true," : "false,";
      line_ += frame.found ? "true," : "false,";
      Num(line_, mean, true);
      line_ += '\n';
    }
  } else {
    line_ += "{\"step\":" + std::to_string(frame.step) + ",\"signal_on\":" + (frame.signal_on ? "true" : "false") +
             ",\"found\":" + (frame.found ? "true" : "false") + ",\"robots\":[";
    for (const RobotFrame& r : frame.robots) {
      if (r.id) line_ += ',';
      line_ += "{\"id\":" + std::to_string(r.id) + ",\"role\":\"" + RoleName(r.role) + "\",\"mode\":\"" +
               ModeName(r.mode) + "\",\"x\":";
      Num(line_, r.position.x, false);
      line_ += ",\"y\":";
      Num(line_, r.position.y, false);
      line_ += ",\"goal\":";
      Array(line_, r.has_goal, {r.goal.x, r.goal.y});
      line_ += ",\"rssi\":";
      Num(line_, r.rssi, false);
      line_ += ",\"best\":";
      Array(line_, r.has_estimate, {r.best_position.x, r.best_position.y, r.best_rssi});
      line_ += std::string(",\"knows_found\":") + (r.knows_found ? "true" : "false") + "}";
    }
    line_ += "],\"node_idleness\":[";
    for (std::size_t i = 0; i < frame.node_idleness.size(); ++i) {
      if (i) line_ += ',';
      Num(line_, frame.node_idleness[i], false);
    }
    line_ += "]}\n";
  }
  if (std::fputs(line_.c_str(), f_) < 0) failed_ = true;
}

Status TelemetryFileWriter::Close() {
  const bool flush_failed = std::fflush(f_) != 0;
  const bool close_failed = std::fclose(f_) != 0;
  f_ = nullptr;
  if (failed_ || flush_failed || close_failed) {
    return Status::IoError("--telemetry " + path_ + ": write failed");
  }
  return Status::Ok();
}

}  // namespace vigil
