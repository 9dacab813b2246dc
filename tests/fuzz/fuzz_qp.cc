// libFuzzer harness: SolveQp on decoded instances (n, m, G, h, q, a warm
// start), entries including NaN, inf, huge, tiny and subnormal values. Every
// answer must keep the promises of core/qp_solver.h (tests/qp_check.h):
// optimal answers feasible within the documented tolerance with multipliers
// >= 0, infeasible answers with a certificate, non-finite input rejected.
// With SAFEQP_FUZZ_PRINT set, the decoded instance is printed in the format
// of tests/fixtures/qp/*.txt (to turn a finding into a regression fixture).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "qp_check.h"
#include "safeqp/core/qp_solver.h"

namespace {

class Reader {
 public:
  Reader(const std::uint8_t* d, size_t n) : d_(d), n_(n) {}
  std::uint8_t Byte() { return pos_ < n_ ? d_[pos_++] : 0; }
  double Raw() {
    std::uint64_t b = 0;
    for (int i = 0; i < 8; ++i) b |= static_cast<std::uint64_t>(Byte()) << (8 * i);
    double v;
    std::memcpy(&v, &b, sizeof v);
    return v;
  }
  // One entry: the selector byte picks a class of values.
  double Value() {
    const std::uint8_t s = Byte();
    const std::uint8_t a = Byte();
    const double sign = (s & 0x80) ? -1.0 : 1.0;
    switch (s & 0x7) {
      case 0:
        return 0.0;
      case 1:
        return sign * (a % 9);  // small integers
      case 2:
        return sign * std::pow(10.0, static_cast<int>(a % 16) - 8);  // 1e-8 .. 1e7
      case 3:
        return sign *
               std::ldexp(1.0 + Byte() / 256.0, static_cast<int>(a) * 8 - 1024);  // any range
      case 4:
        return sign * (a / 16.0 - 8.0) * (1.0 + Byte() / 1024.0);
      case 5:
        return Raw();  // any bits: NaN, inf, subnormal
      case 6:
        return sign * std::pow(10.0, -(static_cast<int>(a % 40))) * (1.0 + Byte() / 256.0);
      default:
        return sign * (1.0 + a / 64.0);
    }
  }

 private:
  const std::uint8_t* d_;
  size_t n_;
  size_t pos_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  Reader rd(data, size);
  const int n = 1 + rd.Byte() % 4;
  const int m = rd.Byte() % 25;
  std::vector<double> G(static_cast<size_t>(n) * m), h(m), q(n);
  for (double& v : q) v = rd.Value();
  for (int k = 0; k < m; ++k) {
    for (int i = 0; i < n; ++i) G[k * n + i] = rd.Value();
    h[k] = rd.Value();
  }
  safeqp::ActiveSet warm;
  warm.size = rd.Byte() % (safeqp::kMaxQpVars + 1);
  for (int c = 0; c < warm.size; ++c) warm.index[c] = static_cast<int>(rd.Byte() % 32) - 2;
  if (std::getenv("SAFEQP_FUZZ_PRINT") != nullptr) {
    std::printf("n %d\nG", n);
    for (double v : G) std::printf(" %.17g", v);
    std::printf("\nh");
    for (double v : h) std::printf(" %.17g", v);
    std::printf("\nq");
    for (double v : q) std::printf(" %.17g", v);
    std::printf("\n");
    std::fflush(stdout);
  }
  const safeqp::ActiveSet* const starts[2] = {nullptr, &warm};
  for (const safeqp::ActiveSet* w : starts) {
    safeqp::QpResult r;
    safeqp::SolveQp(n, m, G.data(), h.data(), q.data(), w, &r);
    const std::string e = safeqp_test::CheckQpPromises(n, m, G.data(), h.data(), q.data(), r);
    if (!e.empty()) {
      std::fprintf(stderr, "%s: %s\n", w ? "warm" : "cold", e.c_str());
      std::abort();
    }
  }
  return 0;
}
