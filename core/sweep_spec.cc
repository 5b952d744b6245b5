#include "core/sweep_spec.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "core/params_json.h"
#include "core/patrol_strategy.h"
#include "core/printable.h"
#include "core/random.h"

namespace vigil {
namespace {

using nlohmann::json;

// Finds repeated keys, which nlohmann::json would silently collapse to the
// last one, by walking the document with the SAX interface.
class DuplicateKeys : public nlohmann::json_sax<json> {
 public:
  std::vector<SpecError> errors;

  bool null() override { return Value(); }
  bool boolean(bool) override { return Value(); }
  bool number_integer(number_integer_t) override { return Value(); }
  bool number_unsigned(number_unsigned_t) override { return Value(); }
  bool number_float(number_float_t, const string_t&) override { return Value(); }
  bool string(string_t&) override { return Value(); }
  bool binary(binary_t&) override { return Value(); }
  bool start_object(std::size_t) override {
    Enter();
    frames_.push_back({true, 0, {}, ""});
    return true;
  }
  bool key(string_t& k) override {
    Frame& f = frames_.back();
    if (!f.keys.insert(k).second) errors.push_back({Path() + "/" + k, "duplicate key"});
    f.key = k;
    return true;
  }
  bool end_object() override { return Leave(); }
  bool start_array(std::size_t) override {
    Enter();
    frames_.push_back({false, 0, {}, ""});
    return true;
  }
  bool end_array() override { return Leave(); }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;
  }

 private:
  struct Frame {
    bool object;
    std::size_t index;
    std::set<std::string> keys;
    std::string key;
  };
  std::string Path() const {
    std::string p;
    for (std::size_t i = 0; i + 1 < frames_.size(); ++i) {
      const Frame& f = frames_[i];
      p += "/" + (f.object ? f.key : std::to_string(f.index));
    }
    return p;
  }
  bool Value() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
    return true;
  }
  void Enter() {}
  bool Leave() {
    frames_.pop_back();
    return Value();
  }
  std::vector<Frame> frames_;
};

std::string LineCol(std::string_view text, std::size_t byte) {
  int line = 1, col = 1;
  for (std::size_t i = 0; i + 1 < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

// `text` with every byte that is not printable ASCII as \xHH: a parser's
// "last read" excerpt of malformed input (ill-formed UTF-8, say) must not
// carry the malformed bytes into the message.
std::string Printable(std::string_view text) {
  std::string out;
  for (unsigned char c : text) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

// A name a client gave, for a message: printable, and at most 64 bytes.
std::string Quoted(std::string_view name) {
  const std::string p = Printable(name.substr(0, 64));
  return "'" + p + (name.size() > 64 ? "...'" : "'");
}

// An axis given as a list: each value a number, string or boolean.
std::vector<std::string> ListValues(const json& v, const std::string& path, std::vector<SpecError>& errors) {
  std::vector<std::string> out;
  if (v.empty()) errors.push_back({path, "must list at least one value"});
  for (std::size_t i = 0; i < v.size(); ++i) {
    auto t = JsonScalarText(v[i]);
    if (!t) {
      errors.push_back({path + "/" + std::to_string(i), "must be a number, string or boolean"});
    } else {
      out.push_back(*t);
    }
  }
  return out;
}

// A range's from, to and step (1 if not given), or nullopt with the errors.
std::optional<std::array<double, 3>> RangeBounds(const json& v, const std::string& path,
                                                 std::vector<SpecError>& errors) {
  bool ok = true;
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (it.key() != "from" && it.key() != "to" && it.key() != "step") {
      errors.push_back({path + "/" + it.key(), "unknown key (a range has from, to, step)"});
      ok = false;
    }
  }
  std::array<double, 3> r = {0, 0, 1};
  const char* names[3] = {"from", "to", "step"};
  for (int i = 0; i < 3; ++i) {
    if (!v.contains(names[i])) {
      if (i < 2) {
        errors.push_back({path + "/" + names[i], "required in a range"});
        ok = false;
      }
      continue;
    }
    const json& x = v[names[i]];
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      errors.push_back({path + "/" + names[i], "must be a number"});
      ok = false;
    } else {
      r[i] = x.get<double>();
    }
  }
  if (!ok) return std::nullopt;
  return r;
}

// The number of values of a range from r[0] to r[1] by r[2], or nullopt
// with the error when the range is empty, backwards or too long.
std::optional<double> RangeCount(const std::array<double, 3>& r, const std::string& path, std::size_t max_values,
                                 std::vector<SpecError>& errors) {
  if (!(r[2] > 0)) {
    errors.push_back({path + "/step", "must be > 0"});
    return std::nullopt;
  }
  if (r[1] < r[0]) {
    errors.push_back({path + "/to", "must be >= from"});
    return std::nullopt;
  }
  const double count = std::floor((r[1] - r[0]) / r[2] + 1e-9) + 1;
  if (count > static_cast<double>(max_values)) {
    // The count may be far beyond any integer type (step 1e-300): then it
    // is written as a double, never converted.
    char n[32];
    if (!std::isfinite(count)) {
      std::snprintf(n, sizeof n, "over 1e308");
    } else {
      std::snprintf(n, sizeof n, count < 1e15 ? "%.0f" : "%.3g", count);
    }
    errors.push_back({path, std::string("a range of ") + n + " values is too long (at most " +
                                std::to_string(max_values) + ")"});
    return std::nullopt;
  }
  return count;
}

// An axis given as a numeric range {"from", "to", "step"} (inclusive).
std::vector<std::string> RangeValues(const json& v, const std::string& path, std::vector<SpecError>& errors,
                                     std::size_t max_values) {
  std::vector<std::string> out;
  const std::optional<std::array<double, 3>> r = RangeBounds(v, path, errors);
  if (!r) return out;
  const std::optional<double> count = RangeCount(*r, path, max_values, errors);
  if (!count) return out;
  const bool integral = v["from"].is_number_integer() && (!v.contains("step") || v["step"].is_number_integer());
  for (long long i = 0; i < static_cast<long long>(*count); ++i) {
    // from + i*step carries binary noise (0.1 + 2*0.1 = 0.30000000000000004):
    // 12 significant digits give back the decimals the user meant.
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.12g", (*r)[0] + i * (*r)[2]);
    const double x = std::strtod(buf, nullptr);
    out.push_back(integral ? std::to_string(static_cast<long long>(std::llround(x))) : *JsonScalarText(json(x)));
  }
  return out;
}

// A list of values, or a numeric range {"from", "to", "step"} (inclusive).
std::vector<std::string> AxisValues(const json& v, const std::string& path, std::vector<SpecError>& errors,
                                    std::size_t max_values) {
  if (v.is_array()) return ListValues(v, path, errors);
  if (v.is_object()) return RangeValues(v, path, errors, max_values);
  errors.push_back({path, "must be a list of values or a range {\"from\", \"to\", \"step\"}"});
  return {};
}

// "field: rule" from TrialParams::Validate or SetTrialParam, as "rule".
std::string Rule(const Status& s) {
  const std::string& m = s.message();
  const auto colon = m.find(": ");
  return colon == std::string::npos ? m : m.substr(colon + 2);
}

const std::set<std::string> kPerMap = {"map", "n", "source"};

// The field a TrialParams message names: "onset_max: ..." -> "onset_max".
std::string FieldOf(const Status& s) { return s.message().substr(0, s.message().find(':')); }

// One side of a rule between fields over a grid: the axis of the field and
// the index of its extreme value, or no axis (the value is fixed).
struct RuleSide {
  const SweepAxis* axis = nullptr;
  std::size_t value = 0;
};

// The index of the largest (or smallest) value of `axis`, an axis of
// `field`, compared as numbers: the rules relate numeric fields only.
std::size_t ExtremeValue(const SweepAxis& axis, const TrialParams& base, const std::string& field, bool largest) {
  std::size_t at = 0;
  double best = 0;
  for (std::size_t i = 0; i < axis.values.size(); ++i) {
    TrialParams p = base;
    SetTrialParam(p, field, axis.values[i]);
    const double v = std::strtod(FormatTrialParam(p, field).c_str(), nullptr);
    if (i == 0 || (largest ? v > best : v < best)) {
      best = v;
      at = i;
    }
  }
  return at;
}

// --- validation, one part of the spec at a time ------------------------------
//
// Each part's validator adds its errors in the order a reader meets the
// parts: the top level (keys, name, description, size, base_seed, repeats),
// /fixed, /grid and the rules between parameters, /maps, and last the trial
// count. What a part needs of the parts before it (the fixed values, k) is
// in the Validation they share.

const char kKPath[] = "/grid/k";

// What validation has found so far: the errors, the spec as far as it is
// valid, and what later parts need of earlier ones.
struct Validation {
  std::vector<SpecError> errors;
  SweepSpec spec;
  TrialParams base;                   // the defaults with every valid fixed value set
  bool base_valid = true;             // every fixed value within its own range
  bool axes_valid = true;             // every axis value within its own range, given base
  std::set<std::string> listed_axes;  // paths of axes given as a list (their values have paths of their own)
  std::vector<std::string> axis_paths;  // spec.axes[i]'s path: "/grid/NAME"

  bool IsFixed(const std::string& name) const {
    for (const auto& f : spec.fixed) {
      if (f.first == name) return true;
    }
    return false;
  }
};

// The text as JSON, or nullopt with the reason in `errors`. Repeated keys
// go into `errors` as well, but leave a document to check further.
std::optional<json> ParseJson(std::string_view text, std::vector<SpecError>& errors) {
  // nlohmann's parser takes a NUL byte for the end of the input: what
  // follows one would be silently ignored (and stored).
  if (const auto nul = text.find('\0'); nul != std::string_view::npos) {
    errors.push_back({"", "not valid JSON at " + LineCol(text, nul + 1) + ": a NUL byte"});
    return std::nullopt;
  }
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    std::string what = e.what();
    const auto msg = what.find("syntax error");
    errors.push_back({"", "not valid JSON at " + LineCol(text, e.byte) +
                              (msg == std::string::npos ? "" : ": " + Printable(what.substr(msg)))});
    return std::nullopt;
  } catch (const json::exception& e) {
    // Not a syntax error but still unreadable: a number too large for a
    // double (1e400) is out_of_range.406.
    std::string what = e.what();
    const auto close = what.find("] ");
    errors.push_back({"", "not valid JSON: " + Printable(close == std::string::npos ? what : what.substr(close + 2))});
    return std::nullopt;
  }
  DuplicateKeys dup;
  json::sax_parse(text, &dup);
  errors.insert(errors.end(), dup.errors.begin(), dup.errors.end());
  return j;
}

void CheckTopLevelKeys(const json& j, Validation& v) {
  static const std::set<std::string> top = {"name", "description", "base_seed", "repeats",
                                            "maps", "grid", "fixed", "variants"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!top.count(it.key())) v.errors.push_back({"/" + it.key(), "unknown key"});
  }
}

void CheckName(const json& j, Validation& v) {
  if (!j.contains("name") || !j["name"].is_string() || j["name"].get<std::string>().empty() ||
      j["name"].get<std::string>().size() > 200) {
    v.errors.push_back({"/name", "required, a non-empty string of at most 200 characters"});
  } else if (const std::string c = FirstControl(j["name"].get<std::string>()); !c.empty()) {
    // A name is printed by `vigil list` and `status` and shown by the page:
    // escapes in it would be instructions to the terminal.
    v.errors.push_back({"/name", "must not contain control or invisible format characters (" + c + ")"});
  } else {
    v.spec.name = j["name"].get<std::string>();
  }
}

void CheckDescription(const json& j, Validation& v) {
  if (!j.contains("description")) return;
  if (!j["description"].is_string()) {
    v.errors.push_back({"/description", "must be a string"});
    return;
  }
  const std::string& d = j["description"].get_ref<const std::string&>();
  if (d.size() > kMaxDescriptionBytes) {
    v.errors.push_back({"/description", "at most " + std::to_string(kMaxDescriptionBytes) + " bytes, got " +
                                            std::to_string(d.size())});
  } else if (const std::string c = FirstControlInText(d); !c.empty()) {
    // Shown by the page and `vigil status`: lines and tabs are the
    // author's, an escape would be an instruction to the terminal.
    v.errors.push_back({"/description", "must not contain control characters other than newline and tab (" + c + ")"});
  } else {
    v.spec.description = d;
  }
}

void CheckSize(std::string_view text, const SweepLimits& limits, Validation& v) {
  if (text.size() > limits.max_spec_bytes) {
    v.errors.push_back({"", "the spec is " + std::to_string(text.size()) + " bytes, over the limit of " +
                                std::to_string(limits.max_spec_bytes) +
                                " (a spec is stored with its sweep; give long axes as ranges)"});
  }
}

void CheckBaseSeed(const json& j, Validation& v) {
  if (!j.contains("base_seed")) {
    v.errors.push_back({"/base_seed", "required, an unsigned 64-bit integer"});
  } else if (j["base_seed"].is_number_unsigned() ||
             (j["base_seed"].is_number_integer() && j["base_seed"].get<std::int64_t>() >= 0)) {
    v.spec.base_seed = j["base_seed"].get<std::uint64_t>();
  } else {
    v.errors.push_back({"/base_seed", "must be an unsigned 64-bit integer"});
  }
}

void CheckRepeats(const json& j, Validation& v) {
  if (!j.contains("repeats")) {
    v.errors.push_back({"/repeats", "required, an integer >= 1"});
  } else if (!j["repeats"].is_number_integer() || j["repeats"].get<std::int64_t>() < 1 ||
             j["repeats"].get<std::int64_t>() > 1'000'000) {
    v.errors.push_back({"/repeats", "must be an integer between 1 and 1000000"});
  } else {
    v.spec.repeats = j["repeats"].get<int>();
  }
}

// Every member of the top level but /fixed, /grid and /maps.
void CheckTopLevel(const json& j, std::string_view text, const SweepLimits& limits, Validation& v) {
  CheckTopLevelKeys(j, v);
  CheckName(j, v);
  CheckDescription(j, v);
  CheckSize(text, limits, v);  // after the description, the usual reason, so that it is named
  CheckBaseSeed(j, v);
  CheckRepeats(j, v);
}

// /fixed's values, checked one by one on top of the defaults.
void CheckFixedValues(const json& f, Validation& v) {
  if (!f.is_object()) {
    v.errors.push_back({"/fixed", "must be an object of parameter: value"});
    return;
  }
  for (auto it = f.begin(); it != f.end(); ++it) {
    const std::string path = "/fixed/" + it.key();
    if (kPerMap.count(it.key()) || it.key() == "k" || it.key() == "seed") {
      v.errors.push_back({path, it.key() == "seed" ? "seeds derive from base_seed; set that"
                                                   : "set per map in /maps or in /grid"});
      continue;
    }
    auto t = JsonScalarText(*it);
    if (!t) {
      v.errors.push_back({path, "must be a number, string or boolean"});
      continue;
    }
    if (Status s = SetTrialParam(v.base, it.key(), *t); !s.ok()) {
      v.errors.push_back({path, Rule(s)});
      continue;
    }
    v.spec.fixed.emplace_back(it.key(), *t);
  }
}

// /fixed: its values, then each field on its own range (the rules between
// fields are checked once the grid is known: a rule may relate a fixed
// value to an axis).
void CheckFixed(const json& j, Validation& v) {
  if (j.contains("fixed")) CheckFixedValues(j["fixed"], v);
  TrialParams probe = v.base;
  probe.k = 0;
  if (Status s = probe.ValidateEach(); !s.ok()) {
    v.base_valid = false;
    const std::string field = FieldOf(s);
    v.errors.push_back({v.IsFixed(field) ? "/fixed/" + field : "/fixed", v.IsFixed(field) ? Rule(s) : s.message()});
  }
}

// A k axis: "all" (0..n for each n), or integers >= 0, each once.
void CheckKAxis(const json& k, const std::string& path, bool& k_all, std::vector<int>& ks, Validation& v) {
  if (k.is_string() && k.get<std::string>() == "all") {
    k_all = true;
    return;
  }
  for (const std::string& value : AxisValues(k, path, v.errors, 100000)) {
    TrialParams probe;
    if (!SetTrialParam(probe, "k", value).ok() || probe.k < 0) {
      v.errors.push_back({path, "'" + value + "' is not an integer >= 0"});
      continue;
    }
    if (std::find(ks.begin(), ks.end(), probe.k) != ks.end()) {
      v.errors.push_back({path, "value " + value + " is listed twice"});
      continue;
    }
    ks.push_back(probe.k);
  }
}

// The values of axis `name` that are valid on top of the fixed ones: a
// list, a range, or (`single`, in a variant) one value.
std::vector<std::string> ValidAxisValues(const std::string& name, const json& given, const std::string& path,
                                         bool single, Validation& v) {
  std::vector<std::string> valid;
  std::vector<std::string> values;
  if (single) {
    if (auto t = JsonScalarText(given)) {
      values.push_back(*t);
    } else {
      v.errors.push_back({path, "must be a value, a list of values or a range {\"from\", \"to\", \"step\"}"});
    }
  } else {
    values = AxisValues(given, path, v.errors, 100000);
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::string vpath = given.is_array() ? path + "/" + std::to_string(i) : path;
    TrialParams probe = v.base;
    if (Status s = SetTrialParam(probe, name, values[i]); !s.ok()) {
      v.errors.push_back({vpath, Rule(s)});
      continue;
    }
    // Its own range only: a failure is this value's doing. Rules between
    // fields are checked over the whole grid (CheckRules).
    probe.k = 0;
    if (Status s = probe.ValidateEach(); v.base_valid && !s.ok()) {
      const bool own = s.message().rfind(name + ":", 0) == 0;
      v.errors.push_back({vpath, own ? Rule(s) : s.message()});
      v.axes_valid = false;
      continue;
    }
    valid.push_back(values[i]);
  }
  return valid;
}

bool KnownParam(const std::string& name) {
  for (const ParamInfo& info : TrialParamInfo()) {
    if (name == info.name) return true;
  }
  return false;
}

// The axis of parameter `name` given at `path` (a list, a range, "all" for
// patrol, or in a variant one value), or nullopt with the errors.
std::optional<SweepAxis> AxisAt(const std::string& name, const json& given, const std::string& path,
                                bool in_variant, Validation& v) {
  if (!KnownParam(name)) {
    v.errors.push_back({path, "unknown parameter"});
    return std::nullopt;
  }
  // "patrol": "all" is every registered strategy in registry order
  // (core/patrol_strategies.def), as if listed.
  json all = json::array();
  const bool patrol_all = name == "patrol" && given.is_string() && given.get<std::string>() == "all";
  if (patrol_all) {
    for (const std::string& strategy : PatrolStrategyList()) all.push_back(strategy);
  }
  const json& values = patrol_all ? all : given;
  if (values.is_array()) v.listed_axes.insert(path);
  const bool single = in_variant && !values.is_array() && !values.is_object();
  SweepAxis axis{name, ValidAxisValues(name, values, path, single, v)};
  std::set<std::string> seen;
  for (const std::string& value : axis.values) {
    if (!seen.insert(value).second) v.errors.push_back({path, "value " + value + " is listed twice"});
  }
  return axis;
}

// /grid/NAME for a parameter other than k, n, map, source and seed.
void CheckAxis(const std::string& name, const json& given, const std::string& path, Validation& v) {
  if (v.IsFixed(name)) {
    v.errors.push_back({path, "also set in /fixed/" + name + "; give it in one place"});
    return;
  }
  if (std::optional<SweepAxis> axis = AxisAt(name, given, path, /*in_variant=*/false, v)) {
    v.spec.axes.push_back(std::move(*axis));
    v.axis_paths.push_back(path);
  }
}

// /grid/patrol given as a string: "all" (AxisAt), or an error.
void CheckPatrolAll(const json& given, const std::string& path, Validation& v) {
  if (given.get<std::string>() != "all") {
    v.errors.push_back({path, "must be \"all\" or a list of strategies (known: " + PatrolStrategyNames() + "), got " +
                                  Quoted(given.get<std::string>())});
    return;
  }
  CheckAxis("patrol", given, path, v);
}

// An axis as a rule check sees it: the axis and the path of its values.
struct PlacedAxis {
  const SweepAxis* axis;
  std::string path;     // "/grid/steps", "/variants/1/give_up_after"
  bool from_variant;
};

// The axis of `field` among `axes` (or none) and its largest (or smallest)
// value.
RuleSide Extreme(const std::vector<PlacedAxis>& axes, const TrialParams& base, const std::string& field,
                 bool largest, const PlacedAxis** placed) {
  *placed = nullptr;
  for (const PlacedAxis& a : axes) {
    if (a.axis->param == field) *placed = &a;
  }
  if (*placed == nullptr) return {};
  return {(*placed)->axis, ExtremeValue(*(*placed)->axis, base, field, largest)};
}

// One rule between two fields (TrialParamRules) at the extremes of `axes`
// (the grid's, and a variant's when `variant` is not empty): the largest
// `lower` with the smallest `upper`.
void CheckRule(const ParamRule& rule, const std::vector<PlacedAxis>& axes, const std::string& variant,
               Validation& v) {
  const std::string lower = rule.lower, upper = rule.upper;
  const PlacedAxis *lo_at = nullptr, *up_at = nullptr;
  const RuleSide lo = Extreme(axes, v.base, lower, /*largest=*/true, &lo_at);
  const RuleSide up = Extreme(axes, v.base, upper, /*largest=*/false, &up_at);
  TrialParams probe = v.base;
  if (lo.axis) SetTrialParam(probe, lower, lo.axis->values[lo.value]);
  if (up.axis) SetTrialParam(probe, upper, up.axis->values[up.value]);
  const Status s = rule.check(probe);
  if (s.ok()) return;
  auto add = [&v](SpecError e) {
    // The grid's own breach is the same in every variant: listed once.
    for (const SpecError& seen : v.errors) {
      if (seen.path == e.path && seen.message == e.message) return;
    }
    v.errors.push_back(std::move(e));
  };
  const std::string field = FieldOf(s);  // the one the message names
  if (!lo.axis && !up.axis) {
    // Both fixed (or one a default): blame a fixed one, the named first.
    const std::string other = field == lower ? upper : lower;
    const std::string blamed = v.IsFixed(field) ? field : v.IsFixed(other) ? other : "";
    add({blamed.empty() ? "/fixed" : "/fixed/" + blamed, blamed == field ? Rule(s) : s.message()});
    return;
  }
  // Blame the axis the message names, else the other, at the value that
  // breaks the rule.
  const bool blame_lower = (field == lower && lo.axis) || !up.axis;
  const RuleSide& at = blame_lower ? lo : up;
  const PlacedAxis& placed = *(blame_lower ? lo_at : up_at);
  const std::string blamed = at.axis->param;
  const std::string vpath = placed.path + (v.listed_axes.count(placed.path) ? "/" + std::to_string(at.value) : "");
  const bool variant_part = (lo_at && lo_at->from_variant) || (up_at && up_at->from_variant);
  add({vpath, (blamed == field ? Rule(s) : s.message()) + " (with " + lower + " = " + FormatTrialParam(probe, lower) +
                  ", " + upper + " = " + FormatTrialParam(probe, upper) +
                  (variant_part && placed.path.rfind(variant, 0) != 0 ? ", in " + variant : "") + ")"});
}

// Rules between parameters (onset_max < steps, say) over every combination
// of the grid, and of each variant's grid, without enumerating them: each
// rule relates two fields monotonically (TrialParamRules), so it holds for
// every combination iff it holds at the extremes (CheckRule), whatever the
// grid's size. k against n is checked per map (CheckKAgainstN).
void CheckRules(Validation& v) {
  // (An axis left without values has its error already.)
  auto has_values = [](const SweepAxis& a) { return !a.values.empty(); };
  bool every_axis_has_values = std::all_of(v.spec.axes.begin(), v.spec.axes.end(), has_values);
  for (const SweepVariant& var : v.spec.variants) {
    every_axis_has_values &= std::all_of(var.axes.begin(), var.axes.end(), has_values);
  }
  if (!v.base_valid || !v.axes_valid || !every_axis_has_values) return;
  std::vector<PlacedAxis> grid;
  for (std::size_t a = 0; a < v.spec.axes.size(); ++a) grid.push_back({&v.spec.axes[a], v.axis_paths[a], false});
  // A spec without variants is the grid alone; with them, each variant.
  const std::size_t arms = std::max<std::size_t>(1, v.spec.variants.size());
  for (std::size_t i = 0; i < arms; ++i) {
    std::vector<PlacedAxis> axes = grid;
    std::string variant;
    if (!v.spec.variants.empty()) {
      variant = "/variants/" + std::to_string(i);
      const SweepVariant& var = v.spec.variants[i];
      for (std::size_t a = 0; a < var.axes.size(); ++a) {
        axes.push_back({&var.axes[a], variant + "/" + var.axes[a].param, true});
      }
    }
    for (const ParamRule& rule : TrialParamRules()) {
      const std::string lower = rule.lower, upper = rule.upper;
      if (lower == "k" || lower == "n" || upper == "k" || upper == "n") continue;
      CheckRule(rule, axes, variant, v);
    }
  }
}

// /grid: its axes in name order (nlohmann keeps keys sorted).
void CheckGrid(const json& j, Validation& v) {
  if (!j.contains("grid")) {
    v.errors.push_back({"/grid", "required: an object of parameter: values (use {} for none)"});
    return;
  }
  if (!j["grid"].is_object()) {
    v.errors.push_back({"/grid", "must be an object of parameter: values"});
    return;
  }
  bool k_given = false;
  const json& g = j["grid"];
  for (auto it = g.begin(); it != g.end(); ++it) {
    const std::string& name = it.key();
    const std::string path = "/grid/" + name;
    if (kPerMap.count(name)) {
      v.errors.push_back({path, "set " + name + " per map in /maps"});
    } else if (name == "seed") {
      v.errors.push_back({path, "seeds derive from base_seed and each trial's parameters"});
    } else if (name == "k") {
      k_given = true;
      CheckKAxis(*it, path, v.spec.k_all, v.spec.k, v);
    } else if (name == "patrol" && it->is_string()) {
      CheckPatrolAll(*it, path, v);
    } else {
      CheckAxis(name, *it, path, v);
    }
  }
  if (!k_given) v.errors.push_back({kKPath, "required: \"all\", a list or a range"});
}

// /variants/i: parameters of its own (none of the grid's or the fixed
// ones), each a value, a list or a range, and k in place of /grid/k.
SweepVariant CheckVariant(const json& var, const std::string& path, Validation& v) {
  SweepVariant out;
  for (auto it = var.begin(); it != var.end(); ++it) {
    const std::string& name = it.key();
    const std::string vpath = path + "/" + name;
    if (kPerMap.count(name)) {
      v.errors.push_back({vpath, "set " + name + " per map in /maps"});
    } else if (name == "seed") {
      v.errors.push_back({vpath, "seeds derive from base_seed and each trial's parameters"});
    } else if (name == "k") {
      out.has_k = true;
      CheckKAxis(it->is_number() ? json::array({*it}) : *it, vpath, out.k_all, out.k, v);
    } else if (v.IsFixed(name)) {
      v.errors.push_back({vpath, "also set in /fixed/" + name + "; give it in one place"});
    } else if (std::any_of(v.spec.axes.begin(), v.spec.axes.end(), [&](const SweepAxis& a) { return a.param == name; })) {
      v.errors.push_back({vpath, "also set in /grid/" + name + "; give it in one place"});
    } else if (std::optional<SweepAxis> axis = AxisAt(name, *it, vpath, /*in_variant=*/true, v)) {
      if (!v.listed_axes.count(vpath) && !it->is_object()) out.single.insert(name);
      out.axes.push_back(std::move(*axis));
    }
  }
  return out;
}

// The values of `name` in a variant, as trials print them: its axis', or
// the one every trial without the axis has (the default, as a variant's
// parameter is never fixed).
std::set<std::string> VariantValues(const SweepVariant& var, const std::string& name, const Validation& v) {
  std::set<std::string> out;
  for (const SweepAxis& a : var.axes) {
    if (a.param != name) continue;
    for (const std::string& value : a.values) {
      TrialParams p = v.base;
      SetTrialParam(p, name, value);
      out.insert(FormatTrialParam(p, name));
    }
    return out;
  }
  out.insert(FormatTrialParam(v.base, name));
  return out;
}

// Two variants that share a trial would run it twice, with one seed: for
// every pair, some parameter (or k) must tell all their trials apart.
void CheckVariantsDisjoint(Validation& v) {
  const std::vector<SweepVariant>& vars = v.spec.variants;
  for (std::size_t j = 1; j < vars.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      const SweepVariant& a = vars[i];
      const SweepVariant& b = vars[j];
      const bool a_all = a.has_k ? a.k_all : v.spec.k_all, b_all = b.has_k ? b.k_all : v.spec.k_all;
      const std::vector<int>& ak = a.has_k ? a.k : v.spec.k;
      const std::vector<int>& bk = b.has_k ? b.k : v.spec.k;
      std::string shared;
      if (a_all && b_all) {
        shared = "k = any";
      } else {
        for (int k : a_all ? bk : ak) {
          if (a_all || b_all || std::find(bk.begin(), bk.end(), k) != bk.end()) {
            shared = "k = " + std::to_string(k);
            break;
          }
        }
      }
      if (shared.empty()) continue;
      std::set<std::string> names;
      for (const SweepAxis& x : a.axes) names.insert(x.param);
      for (const SweepAxis& x : b.axes) names.insert(x.param);
      bool apart = false;
      for (const std::string& name : names) {
        const std::set<std::string> av = VariantValues(a, name, v), bv = VariantValues(b, name, v);
        const auto common = std::find_if(av.begin(), av.end(), [&bv](const std::string& x) { return bv.count(x); });
        if (common == av.end()) {
          apart = true;
          break;
        }
        shared += ", " + name + " = " + *common;
      }
      if (!apart) {
        v.errors.push_back({"/variants/" + std::to_string(j),
                            "shares trials with /variants/" + std::to_string(i) + " (" + shared +
                                "): each would run twice with one seed; give them a parameter that tells them apart"});
      }
    }
  }
}

// /variants: optional, a non-empty list of objects; the sweep is the union
// of the grid crossed with each.
void CheckVariants(const json& j, Validation& v) {
  if (!j.contains("variants")) return;
  const json& vars = j["variants"];
  if (!vars.is_array() || vars.empty()) {
    v.errors.push_back({"/variants", "must be a non-empty list of objects of parameter: values"});
    return;
  }
  const std::size_t errors_before = v.errors.size();
  for (std::size_t i = 0; i < vars.size(); ++i) {
    const std::string path = "/variants/" + std::to_string(i);
    if (!vars[i].is_object()) {
      v.errors.push_back({path, "must be an object of parameter: values"});
      continue;
    }
    v.spec.variants.push_back(CheckVariant(vars[i], path, v));
  }
  if (v.errors.size() == errors_before && v.spec.variants.size() == vars.size()) CheckVariantsDisjoint(v);
}

// /maps/i/map: a map name, never a path; with a lookup, a map it knows.
// Returns the map's sources when the lookup knows it.
std::optional<std::vector<std::string>> CheckMapName(const json& m, const std::string& path,
                                                     const MapSourcesLookup& lookup, SweepMap& sm,
                                                     std::vector<SpecError>& errors) {
  if (!m.contains("map") || !m["map"].is_string()) {
    errors.push_back({path + "/map", "required, a map name"});
    return std::nullopt;
  }
  sm.map = m["map"].get<std::string>();
  if (sm.map.find('/') != std::string::npos || sm.map == "." || sm.map == ".." || sm.map.empty()) {
    errors.push_back({path + "/map", Quoted(sm.map) + " is not a map name; maps are addressed by name "
                                     "(letters, digits, '_', '-', '.'), never by path"});
    return std::nullopt;
  }
  if (!lookup) return std::nullopt;
  std::optional<std::vector<std::string>> known_sources = lookup(sm.map);
  if (!known_sources) errors.push_back({path + "/map", "unknown map " + Quoted(sm.map)});
  return known_sources;
}

// /maps/i/n: team sizes, JSON integers from 1 to 1000, each once.
void CheckTeamSizes(const json& m, const std::string& path, SweepMap& sm, std::vector<SpecError>& errors) {
  if (!m.contains("n")) {
    errors.push_back({path + "/n", "required, a list of team sizes"});
    return;
  }
  const std::vector<std::string> ns = AxisValues(m["n"], path + "/n", errors, 1000);
  for (std::size_t q = 0; q < ns.size(); ++q) {
    TrialParams probe;
    const std::string npath = path + "/n" + (m["n"].is_array() ? "/" + std::to_string(q) : "");
    // Team sizes are JSON integers (the schema's), not text like "6".
    const bool integer = !m["n"].is_array() || (q < m["n"].size() && m["n"][q].is_number_integer());
    if (!integer || !SetTrialParam(probe, "n", ns[q]).ok() || probe.n < 1 || probe.n > 1000) {
      errors.push_back({npath, "must be an integer between 1 and 1000"});
      continue;
    }
    if (std::find(sm.n.begin(), sm.n.end(), probe.n) != sm.n.end()) {
      errors.push_back({npath, "n = " + ns[q] + " is listed twice"});
      continue;
    }
    sm.n.push_back(probe.n);
  }
}

// /maps/i/sources as a list: names of the map's sources (when it is
// known), each once.
void CheckSourceList(const json& src, const std::string& path,
                     const std::optional<std::vector<std::string>>& known_sources, SweepMap& sm,
                     std::vector<SpecError>& errors) {
  for (std::size_t q = 0; q < src.size(); ++q) {
    const std::string spath = path + "/sources/" + std::to_string(q);
    if (!src[q].is_string()) {
      errors.push_back({spath, "must be a source name"});
      continue;
    }
    const std::string s = src[q].get<std::string>();
    if (known_sources && std::find(known_sources->begin(), known_sources->end(), s) == known_sources->end()) {
      std::string names;
      for (const auto& k : *known_sources) names += (names.empty() ? "" : ", ") + k;
      errors.push_back({spath, "map '" + sm.map + "' has no source '" + s + "' (it has: " +
                                   (names.empty() ? "none" : names) + ")"});
      continue;
    }
    if (std::find(sm.sources.begin(), sm.sources.end(), s) != sm.sources.end()) {
      errors.push_back({spath, "source '" + s + "' is listed twice"});
      continue;
    }
    sm.sources.push_back(s);
  }
}

// /maps/i/sources: "all" (the default: every source of the map, which
// needs the lookup) or a list.
void CheckSources(const json& m, const std::string& path, const MapSourcesLookup& lookup,
                  const std::optional<std::vector<std::string>>& known_sources, SweepMap& sm,
                  std::vector<SpecError>& errors) {
  const json src = m.contains("sources") ? m["sources"] : json("all");
  if (src.is_string() && src.get<std::string>() == "all") {
    if (known_sources) {
      sm.sources = *known_sources;
      if (sm.sources.empty()) errors.push_back({path + "/sources", "map '" + sm.map + "' names no sources"});
    } else if (!lookup) {
      errors.push_back({path + "/sources", "\"all\" needs the map catalog; list the sources"});
    }
  } else if (src.is_array() && !src.empty()) {
    CheckSourceList(src, path, known_sources, sm, errors);
  } else {
    errors.push_back({path + "/sources", "must be \"all\" or a non-empty list of source names"});
  }
}

// Every k of /grid/k, and of each variant's k, within each team size of
// the map (/grid/k only when some variant uses it).
void CheckKAgainstN(const SweepMap& sm, const std::string& path, Validation& v) {
  std::vector<std::pair<std::string, const std::vector<int>*>> lists;
  const std::vector<SweepVariant>& vars = v.spec.variants;
  if (vars.empty() || std::any_of(vars.begin(), vars.end(), [](const SweepVariant& x) { return !x.has_k; })) {
    lists.emplace_back(kKPath, &v.spec.k);
  }
  for (std::size_t i = 0; i < vars.size(); ++i) {
    if (vars[i].has_k) lists.emplace_back("/variants/" + std::to_string(i) + "/k", &vars[i].k);
  }
  for (const auto& [kpath, ks] : lists) {
    for (int n : sm.n) {
      for (int k : *ks) {
        if (k > n) {
          v.errors.push_back({kpath, std::to_string(k) + " exceeds N = " + std::to_string(n) + " (" + path +
                                         "/n, map " + sm.map + ")"});
        }
      }
    }
  }
}

// One entry of /maps.
SweepMap CheckMap(const json& m, const std::string& path, const MapSourcesLookup& lookup, Validation& v) {
  for (auto it = m.begin(); it != m.end(); ++it) {
    if (it.key() != "map" && it.key() != "n" && it.key() != "sources") {
      v.errors.push_back({path + "/" + it.key(), "unknown key"});
    }
  }
  SweepMap sm;
  const std::optional<std::vector<std::string>> known_sources = CheckMapName(m, path, lookup, sm, v.errors);
  CheckTeamSizes(m, path, sm, v.errors);
  CheckSources(m, path, lookup, known_sources, sm, v.errors);
  CheckKAgainstN(sm, path, v);
  return sm;
}

// /maps: maps, their team sizes and sources.
void CheckMaps(const json& j, const MapSourcesLookup& lookup, Validation& v) {
  if (!j.contains("maps") || !j["maps"].is_array() || j["maps"].empty()) {
    v.errors.push_back({"/maps", "required: a non-empty list of {map, n, sources}"});
    return;
  }
  for (std::size_t i = 0; i < j["maps"].size(); ++i) {
    const json& m = j["maps"][i];
    const std::string path = "/maps/" + std::to_string(i);
    if (!m.is_object()) {
      v.errors.push_back({path, "must be an object {map, n, sources}"});
      continue;
    }
    v.spec.maps.push_back(CheckMap(m, path, lookup, v));
  }
}

// The trial count of a valid spec, at least one and within the limit;
// counted without overflow.
void CheckCount(const SweepLimits& limits, Validation& v) {
  const SweepSpec& spec = v.spec;
  long double total = 0;
  long double per_k = spec.repeats;
  for (const SweepAxis& a : spec.axes) per_k *= a.values.size();
  auto count = [&](long double per, bool k_all, std::size_t ks) {
    for (const SweepMap& m : spec.maps) {
      for (int n : m.n) total += per * m.sources.size() * (k_all ? n + 1 : ks);
    }
  };
  if (spec.variants.empty()) count(per_k, spec.k_all, spec.k.size());
  for (const SweepVariant& var : spec.variants) {
    long double per = per_k;
    for (const SweepAxis& a : var.axes) per *= a.values.size();
    count(per, var.has_k ? var.k_all : spec.k_all, var.has_k ? var.k.size() : spec.k.size());
  }
  if (total > static_cast<long double>(limits.max_trials)) {
    v.errors.push_back({"", "the sweep expands to " +
                                std::to_string(static_cast<unsigned long long>(std::min<long double>(total, 1e19L))) +
                                " trials, over the limit of " + std::to_string(limits.max_trials)});
  } else if (total < 1) {
    v.errors.push_back({"", "the sweep expands to no trials"});
  }
}

}  // namespace

std::vector<SpecError> ValidateSweepSpec(std::string_view text, const MapSourcesLookup& lookup,
                                         SweepSpec* out, const SweepLimits& limits) {
  Validation v;
  const std::optional<json> j = ParseJson(text, v.errors);
  if (!j) return v.errors;
  if (!j->is_object()) {
    v.errors.push_back({"", "a sweep spec must be a JSON object"});
    return v.errors;
  }
  CheckTopLevel(*j, text, limits, v);
  CheckFixed(*j, v);
  CheckGrid(*j, v);
  CheckVariants(*j, v);
  CheckRules(v);
  CheckMaps(*j, lookup, v);
  if (v.errors.empty()) CheckCount(limits, v);
  if (v.errors.empty() && out) *out = std::move(v.spec);
  return v.errors;
}

Result<SweepSpec> ParseSweepSpec(std::string_view json_text, const MapSourcesLookup& maps,
                                 const SweepLimits& limits) {
  SweepSpec spec;
  const std::vector<SpecError> errors = ValidateSweepSpec(json_text, maps, &spec, limits);
  if (errors.empty()) return spec;
  std::string msg;
  for (const SpecError& e : errors) msg += (msg.empty() ? "" : "\n") + (e.path.empty() ? "/" : e.path) + ": " + e.message;
  return Status::InvalidArgument(msg);
}

namespace {

// FNV-1a 64, fed piece by piece.
void Feed(std::uint64_t& h, std::string_view s) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
}

// The seed from the hash of every parameter but the seed (ParamsHash): the
// repeat goes in last, so the trials of one configuration share the rest.
std::uint64_t SeedOfHash(std::uint64_t base_seed, std::uint64_t h, int repeat) {
  Feed(h, "repeat=" + std::to_string(repeat));
  return DeriveSeed(base_seed, h);
}

// FNV-1a 64 over "name=value;" for every parameter but the seed.
std::uint64_t ParamsHash(const TrialParams& params) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  auto feed = [&h](std::string_view s) { Feed(h, s); };
  // Parameters added after this scheme was fixed enter the hash only when
  // they differ from their default, so adding one leaves every existing
  // trial's seed as it was.
  static const TrialParams defaults;
  for (const ParamInfo& info : TrialParamInfo()) {
    // interference_distance only measures: a trial measured with it is the
    // same trial as one measured without, so it does not enter the seed.
    if (std::string_view(info.name) == "seed" || std::string_view(info.name) == "interference_distance") continue;
    if (IsLateTrialParam(info.name) &&
        FormatTrialParam(params, info.name) == FormatTrialParam(defaults, info.name)) {
      continue;
    }
    feed(info.name);
    feed("=");
    feed(FormatTrialParam(params, info.name));
    feed(";");
  }
  return h;
}

// Ids that tell plans apart in TrialCache (an address could be reused).
std::atomic<std::uint64_t> next_plan_id{1};

// The last configuration (every parameter but the repeat and the seed)
// this thread decoded, and its hash. Trials are mostly decoded in index
// order (a range, a report batch, an export), and the repeat is the
// fastest-moving digit of the index: the paper's 15 repeats of a
// configuration cost one parameter hash instead of 15 (a parameter hash is
// most of a decode's cost).
struct TrialCache {
  std::uint64_t plan = 0;  // 0: empty
  std::uint64_t config = 0;
  TrialParams params;
  std::uint64_t hash = 0;
};
thread_local TrialCache trial_cache;

}  // namespace

std::uint64_t TrialSeed(std::uint64_t base_seed, const TrialParams& params, int repeat) {
  return SeedOfHash(base_seed, ParamsHash(params), repeat);
}

SweepPlan::SweepPlan(SweepSpec spec) : spec_(std::move(spec)), id_(next_plan_id++) {
  // The arms: the grid alone, or each variant's k and the grid's axes
  // merged with the variant's, in name order.
  auto arm = [this](bool k_all, const std::vector<int>& k, const std::vector<SweepAxis>& own) {
    Arm a{k_all, k, spec_.axes, static_cast<std::uint64_t>(spec_.repeats)};
    a.axes.insert(a.axes.end(), own.begin(), own.end());
    std::stable_sort(a.axes.begin(), a.axes.end(), [](const SweepAxis& x, const SweepAxis& y) { return x.param < y.param; });
    for (const SweepAxis& x : a.axes) a.per_k *= x.values.size();
    arms_.push_back(std::move(a));
  };
  if (spec_.variants.empty()) arm(spec_.k_all, spec_.k, {});
  for (const SweepVariant& v : spec_.variants) {
    arm(v.has_k ? v.k_all : spec_.k_all, v.has_k ? v.k : spec_.k, v.axes);
  }
  arm_total_.assign(arms_.size(), 0);
  for (std::size_t mi = 0; mi < spec_.maps.size(); ++mi) {
    const SweepMap& m = spec_.maps[mi];
    for (int n : m.n) {
      std::vector<std::uint64_t> first{0};
      for (std::size_t a = 0; a < arms_.size(); ++a) {
        first.push_back(first.back() + arms_[a].Count(n));
        arm_total_[a] += arms_[a].Count(n) * m.sources.size();
      }
      const std::uint64_t count = first.back() * m.sources.size();
      blocks_.push_back({m.map, n, total_, count});
      block_map_.push_back(mi);
      arm_first_.push_back(std::move(first));
      total_ += count;
    }
  }
}

std::uint64_t SweepPlan::VariantSize(std::size_t variant) const {
  return variant < arm_total_.size() ? arm_total_[variant] : 0;
}

SweepTrial SweepPlan::Trial(std::uint64_t index) const {
  SweepTrial t;
  t.index = index;
  t.repeat = static_cast<int>(index % static_cast<std::uint64_t>(spec_.repeats));
  const std::uint64_t config = index / static_cast<std::uint64_t>(spec_.repeats);
  TrialCache& cache = trial_cache;
  if (cache.plan != id_ || cache.config != config) {
    cache.params = Configuration(index);
    cache.hash = ParamsHash(cache.params);
    cache.plan = id_;
    cache.config = config;
  }
  t.params = cache.params;
  t.params.seed = SeedOfHash(spec_.base_seed, cache.hash, t.repeat);
  return t;
}

TrialParams SweepPlan::Configuration(std::uint64_t index) const {
  std::size_t b = 0;
  while (index >= blocks_[b].first + blocks_[b].count) ++b;
  std::uint64_t rest = index - blocks_[b].first;
  const SweepMap& m = spec_.maps[block_map_[b]];
  const int n = blocks_[b].n;
  // Outermost first: source, then the arm (by the prefix sums of one
  // source's trials), then within the arm by mixed radix.
  const std::vector<std::uint64_t>& first = arm_first_[b];
  const std::size_t source = rest / first.back();
  rest %= first.back();
  const std::size_t a = static_cast<std::size_t>(std::upper_bound(first.begin(), first.end(), rest) - first.begin()) - 1;
  rest -= first[a];
  const Arm& arm = arms_[a];

  TrialParams p;
  for (const auto& [name, value] : spec_.fixed) SetTrialParam(p, name, value);
  p.map = m.map;
  p.n = n;
  p.source = m.sources[source];
  // Innermost first: repeat, axes (last axis fastest), k.
  rest /= spec_.repeats;
  for (auto x = arm.axes.rbegin(); x != arm.axes.rend(); ++x) {
    SetTrialParam(p, x->param, x->values[rest % x->values.size()]);
    rest /= x->values.size();
  }
  p.k = arm.k_all ? static_cast<int>(rest) : arm.k[rest];
  return p;
}

std::string VariantLabel(const SweepVariant& variant) {
  auto list = [](const std::vector<std::string>& values) {
    std::string out;
    for (const std::string& x : values) out += (out.empty() ? "" : ", ") + x;
    return "[" + out + "]";
  };
  std::string out;
  for (const SweepAxis& a : variant.axes) {
    out += (out.empty() ? "" : " ") + a.param + "=" +
           (variant.single.count(a.param) ? a.values.front() : list(a.values));
  }
  if (variant.has_k) {
    std::vector<std::string> ks;
    for (int k : variant.k) ks.push_back(std::to_string(k));
    out += std::string(out.empty() ? "" : " ") + "k=" + (variant.k_all ? std::string("all") : list(ks));
  }
  return out.empty() ? "(the grid)" : out;
}

LongestTrial LongestTrialOf(const SweepSpec& spec) {
  LongestTrial out{TrialParams{}.steps, ""};
  auto consider = [&](const std::string& value, const std::string& path) {
    TrialParams p;
    if (SetTrialParam(p, "steps", value).ok() && p.steps >= out.steps) out = {p.steps, path};
  };
  for (const auto& [param, value] : spec.fixed) {
    if (param == "steps") {
      out = {0, ""};
      consider(value, "/fixed/steps");
    }
  }
  for (const SweepAxis& a : spec.axes) {
    if (a.param != "steps") continue;
    out = {0, ""};
    for (std::size_t i = 0; i < a.values.size(); ++i) consider(a.values[i], "/grid/steps/" + std::to_string(i));
  }
  // A variant with steps of its own runs those; the others, the above.
  const LongestTrial grid = out;
  bool grid_runs = spec.variants.empty();
  if (!grid_runs) out = {0, ""};
  for (std::size_t v = 0; v < spec.variants.size(); ++v) {
    bool own = false;
    for (const SweepAxis& a : spec.variants[v].axes) {
      if (a.param != "steps") continue;
      own = true;
      const std::string path = "/variants/" + std::to_string(v) + "/steps";
      for (std::size_t i = 0; i < a.values.size(); ++i) {
        consider(a.values[i], spec.variants[v].single.count("steps") ? path : path + "/" + std::to_string(i));
      }
    }
    grid_runs |= !own;
  }
  if (grid_runs && grid.steps >= out.steps) out = grid;
  return out;
}

}  // namespace vigil
