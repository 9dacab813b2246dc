// Shared by the libFuzzer harnesses: a private scratch directory per process
// that mirrors the repository's layout where the loaders resolve relative
// paths (sweep bases, model files, identification data), and writing one
// input there as a file.
#ifndef SAFEQP_TESTS_FUZZ_FUZZ_UTIL_H_
#define SAFEQP_TESTS_FUZZ_FUZZ_UTIL_H_

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace safeqp_fuzz {

namespace fs = std::filesystem;

/// $TMPDIR/safeqp_fuzz_<pid>/, created once with links
///   paper, more, models, sweeps_fixture -> scenarios/... and tests/fixtures/sweep
///   sweeps/base.yaml -> tests/fixtures/sweep/base.yaml
///   data/<every file of identification/data>, models -> scenarios/models
/// so "../paper/sec6b.yaml", "base.yaml", "synthetic_clean.txt" and
/// "../../scenarios/models/crazyflie.yaml" resolve as in the repository.
inline const fs::path& ScratchDir() {
  static const fs::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    fs::path d = fs::path(tmp != nullptr && *tmp ? tmp : "/tmp") /
                 ("safeqp_fuzz_" + std::to_string(::getpid()));
    const fs::path src = SAFEQP_SOURCE_DIR;
    std::error_code ec;
    fs::create_directories(d / "sweeps", ec);
    fs::create_directories(d / "work" / "data", ec);
    fs::create_directories(d / "scenarios", ec);
    for (const char* sub : {"paper", "more", "models", "replay"}) {
      fs::create_directory_symlink(src / "scenarios" / sub, d / sub, ec);
      fs::create_directory_symlink(src / "scenarios" / sub, d / "scenarios" / sub, ec);
    }
    fs::create_symlink(src / "tests/fixtures/sweep/base.yaml", d / "sweeps/base.yaml", ec);
    for (const auto& e : fs::directory_iterator(src / "identification/data", ec)) {
      fs::create_symlink(e.path(), d / "work" / "data" / e.path().filename(), ec);
    }
    return d;
  }();
  return dir;
}

/// Writes data[0..size) to ScratchDir()/rel and returns the path.
inline std::string WriteInput(const std::string& rel, const std::uint8_t* data, size_t size) {
  const fs::path p = ScratchDir() / rel;
  std::ofstream os(p, std::ios::binary | std::ios::trunc);
  os.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p.string();
}

}  // namespace safeqp_fuzz

#endif  // SAFEQP_TESTS_FUZZ_FUZZ_UTIL_H_
