#include "client/cli_common.h"

#include <cstdio>

namespace vigil::cli {

int Fail(const Status& s) {
  std::fprintf(stderr, "vigil: %s\n", s.message().c_str());
  switch (s.code()) {
    case Status::Code::kOk:
      return kExitOk;
    case Status::Code::kInvalidArgument:
      return kExitBadInput;
    case Status::Code::kNotFound:
      return kExitNotFound;
    case Status::Code::kIoError:
      return kExitFailure;
  }
  return kExitFailure;
}

void MapPathOptions::Add(CLI::App& cmd) {
  cmd.add_option("--map-path", dirs,
                 "Folder to search for maps (repeatable; before VIGIL_MAP_PATH and the "
                 "built-in maps/)")
      ->check(CLI::ExistingDirectory)
      ->take_all();
}

}  // namespace vigil::cli
