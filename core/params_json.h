// Trial parameters as a JSON object: `vigil sim --config` files, and the
// leases vigild hands to workers. Keys are TrialParams field names; values
// are numbers, strings or booleans, read exactly as the command-line flags
// are (SetTrialParam), so every way of giving a parameter means the same.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "core/status.h"
#include "core/trial_params.h"

namespace vigil {

// The text SetTrialParam reads for a JSON scalar: strings as they are,
// booleans as true/false, numbers as JSON writes them (doubles in their
// shortest exact form). nullopt for objects, arrays, null and non-finite
// numbers.
std::optional<std::string> JsonScalarText(const nlohmann::json& v);

// Applies every key of the JSON object `json` to `p`. `where` prefixes
// error messages ("trial.json: /warp: unknown parameter"). A key that is
// not a parameter goes to `extra` when given (which may accept it by
// returning OK), else is refused.
using ExtraParam = std::function<Status(const std::string& key, const std::string& text)>;
Status ApplyParamsJson(std::string_view json, TrialParams& p, const std::string& where,
                       const ExtraParam& extra = {});

// Every parameter of `p` as a JSON object of strings (FormatTrialParam's
// text), keys in byte order, no spaces, plus "repeat" when repeat >= 0:
// what a lease carries (ApplyParamsJson reads it back). Written directly,
// not through a JSON document: vigild writes one per trial it hands out.
std::string TrialParamsJson(const TrialParams& p, int repeat = -1);

}  // namespace vigil
