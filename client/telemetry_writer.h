// Telemetry files for plotting: every step of a trial, as NDJSON (one JSON
// object a step, robots and node idleness inside) or as CSV (one row per
// robot per step, with the step's mean node idleness). Readings below the
// sensing floor are null in NDJSON and empty in CSV.
#pragma once

#include <cstdio>
#include <memory>
#include <string>

#include "core/status.h"
#include "core/telemetry.h"

namespace vigil {

class TelemetryFileWriter : public TelemetrySink {
 public:
  // By extension: .csv writes CSV, anything else NDJSON.
  static Result<std::unique_ptr<TelemetryFileWriter>> Open(const std::string& path);
  ~TelemetryFileWriter() override;

  void OnStep(const StepFrame& frame) override;
  // Flushes and closes; reports a write error that happened on the way.
  Status Close();

 private:
  TelemetryFileWriter(std::FILE* f, std::string path, bool csv) : f_(f), path_(std::move(path)), csv_(csv) {}
  std::FILE* f_;
  std::string path_;
  bool csv_;
  bool failed_ = false;
  std::string line_;
};

}  // namespace vigil
