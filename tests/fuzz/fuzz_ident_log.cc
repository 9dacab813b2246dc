// libFuzzer harness: the identification log reader (text tables) on
// arbitrary bytes; the first byte picks the delimiter option, the rest is the
// file. The wanted columns are those of identification/data/*.yaml.
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "safeqp/ident/log_table.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using safeqp::ident::Delimiter;
  if (size == 0) return 0;
  static const Delimiter kDelims[] = {Delimiter::kAuto, Delimiter::kWhitespace, Delimiter::kComma,
                                      Delimiter::kSemicolon, Delimiter::kTab};
  const Delimiter delim = kDelims[data[0] % 5];
  const std::string path = safeqp_fuzz::WriteInput("work/data/fuzz.txt", data + 1, size - 1);
  static const std::vector<std::string> kWanted = {"t", "ux", "uy", "px", "py", "state", "No"};
  safeqp::ident::LogTable table;
  std::vector<safeqp::LoadMessage> errors;
  if (safeqp::ident::ReadTextTable(path, delim, kWanted, &table, &errors)) {
    // A table that loaded is consistent.
    if (table.values.size() != static_cast<size_t>(table.rows()) * table.columns.size()) {
      __builtin_trap();
    }
  }
  return 0;
}
