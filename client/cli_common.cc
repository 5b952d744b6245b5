#include "client/cli_common.h"

#include <cstdio>
#include <exception>

#include "core/printable.h"

namespace vigil::cli {

int Fail(const Status& s) {
  // Messages quote what they refuse (a CSV's field, a file name), which can
  // hold terminal escapes.
  std::fprintf(stderr, "vigil: %s\n", TerminalSafe(s.message(), true).c_str());
  switch (s.code()) {
    case Status::Code::kOk:
      return kExitOk;
    case Status::Code::kInvalidArgument:
      return kExitBadInput;
    case Status::Code::kNotFound:
      return kExitNotFound;
    case Status::Code::kIoError:
    case Status::Code::kCancelled:
    case Status::Code::kResourceExhausted:
      return kExitFailure;
  }
  return kExitFailure;
}

// "NAME" names a source of the map; "X,Y" is a position in metres.
Result<SignalSource> ResolveSource(const MapBundle& b, const std::string& spec) {
  if (spec.empty()) {
    if (b.sources().empty()) {
      return Status::InvalidArgument("--source: map '" + b.name() +
                                     "' names no sources; give one as X,Y in metres");
    }
    return b.sources().front();
  }
  if (const SignalSource* s = b.FindSource(spec)) return *s;
  const auto comma = spec.find(',');
  if (comma != std::string::npos) {
    try {
      std::size_t ex = 0, ey = 0;
      const double x = std::stod(spec.substr(0, comma), &ex);
      const double y = std::stod(spec.substr(comma + 1), &ey);
      if (ex == comma && ey == spec.size() - comma - 1) {
        return b.MakeSource(spec, {x, y}, "--source");
      }
    } catch (const std::exception&) {
    }
  }
  std::string names;
  for (const SignalSource& s : b.sources()) names += (names.empty() ? "" : ", ") + s.name;
  return Status::NotFound("--source: '" + spec + "' is neither a source of map '" + b.name() +
                          "' (" + (names.empty() ? "it has none" : names) +
                          ") nor a position X,Y in metres");
}

void MapPathOptions::Add(CLI::App& cmd) {
  cmd.add_option("--map-path", dirs,
                 "Folder to search for maps (repeatable; before VIGIL_MAP_PATH and the "
                 "built-in maps/)")
      ->check(CLI::ExistingDirectory)
      ->take_all();
}

}  // namespace vigil::cli
