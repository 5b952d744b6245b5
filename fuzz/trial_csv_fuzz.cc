// Fuzzes the trial CSV reader (core/trial_table.h): the whole-table parser
// `vigil analyze` uses and the record splitter under it.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/trial_table.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto rows = vigil::ParseTrialCsv(text, "fuzz.csv");
  (void)rows;
  auto fields = vigil::SplitCsvRecord(text);
  (void)fields;
  return 0;
}
