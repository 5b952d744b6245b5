#include "core/params_json.h"

#include <cmath>

namespace vigil {

std::optional<std::string> JsonScalarText(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!std::isfinite(d)) return std::nullopt;
    TrialParams probe;  // FormatTrialParam's shortest exact text of a double
    probe.g1 = d;
    return FormatTrialParam(probe, "g1");
  }
  return std::nullopt;
}

Status ApplyParamsJson(std::string_view json, TrialParams& p, const std::string& where, const ExtraParam& extra) {
  const nlohmann::json j = nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status::InvalidArgument(where + ": not valid JSON");
  if (!j.is_object()) return Status::InvalidArgument(where + ": expected a JSON object of parameters");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const auto text = JsonScalarText(*it);
    if (!text) return Status::InvalidArgument(where + ": /" + it.key() + ": must be a number, string or boolean");
    bool known = false;
    for (const ParamInfo& info : TrialParamInfo()) known |= it.key() == info.name;
    if (!known && extra) {
      if (Status s = extra(it.key(), *text); !s.ok()) return s.WithPrefix(where + ": /");
      continue;
    }
    if (Status s = SetTrialParam(p, it.key(), *text); !s.ok()) return s.WithPrefix(where + ": /");
  }
  return Status::Ok();
}

}  // namespace vigil
