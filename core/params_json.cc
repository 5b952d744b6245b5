#include "core/params_json.h"

#include <algorithm>
#include <cstdio>
#include <vector>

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

namespace {

// A JSON string literal as nlohmann::json::dump writes it (no ASCII
// escaping): quote, backslash and control characters escaped.
void AppendJsonString(std::string& out, std::string_view v) {
  out += '"';
  for (const char ch : v) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  out += '"';
}

}  // namespace

std::string TrialParamsJson(const TrialParams& p, int repeat) {
  // The keys in the order a JSON object of std::map writes them.
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    for (const ParamInfo& info : TrialParamInfo()) k.push_back(info.name);
    k.push_back("repeat");
    std::sort(k.begin(), k.end());
    return k;
  }();
  std::string out;
  out.reserve(1536);
  out += '{';
  for (const std::string& key : keys) {
    const bool is_repeat = key == "repeat";
    if (is_repeat && repeat < 0) continue;
    if (out.size() > 1) out += ',';
    AppendJsonString(out, key);
    out += ':';
    AppendJsonString(out, is_repeat ? std::to_string(repeat) : FormatTrialParam(p, key));
  }
  out += '}';
  return out;
}

}  // namespace vigil
