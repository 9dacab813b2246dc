// libFuzzer harness: the sweep loader (and the base scenario it loads) on an
// arbitrary sweep file written to the scratch directory's sweeps/, where
// "base.yaml" and "../paper/*.yaml" resolve as in the repository.
#include <cstdint>

#include "fuzz_util.h"
#include "safeqp/io/sweep_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string path = safeqp_fuzz::WriteInput("sweeps/fuzz.yaml", data, size);
  const safeqp::SweepLoadResult r = safeqp::LoadSweepFile(path);
  for (const auto& e : r.errors) {
    if (e.message.empty()) __builtin_trap();
  }
  return 0;
}
