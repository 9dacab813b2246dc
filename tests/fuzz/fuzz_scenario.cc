// libFuzzer harness: the scenario loader on arbitrary text (no crash, no
// hang, no sanitizer report; every rejection is a located error).
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "safeqp/io/scenario_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const safeqp::LoadResult r = safeqp::LoadScenarioString(text, "fuzz.yaml");
  for (const auto& e : r.errors) {
    if (e.message.empty()) __builtin_trap();  // every error says what is wrong
  }
  return 0;
}
