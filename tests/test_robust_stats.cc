// Ratio intervals and verdicts of `safeqp bench` (core/robust_stats.h): the
// exact rank distributions against brute-force enumeration, the coverage of
// the intervals on synthetic timings with a known ratio, and the verdict
// rules (never `slower` or `faster` when the interval contains 1).
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "safeqp/core/robust_stats.h"

namespace {

using safeqp::Classify;
using safeqp::IsRegression;
using safeqp::PairedRatioInterval;
using safeqp::RatioInterval;
using safeqp::UnpairedRatioInterval;
using safeqp::Verdict;

/// A timing sample: `scale` times lognormal noise of spread `sigma`, plus,
/// with probability `spike_p`, a one-sided load spike of up to 3x (what a
/// busy machine does to a round).
std::vector<double> Timings(std::mt19937_64* rng, int n, double scale, double sigma,
                            double spike_p) {
  std::normal_distribution<double> noise(0.0, sigma);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> v(n);
  for (double& x : v) {
    x = scale * std::exp(noise(*rng));
    if (u(*rng) < spike_p) x *= 1 + 2 * u(*rng);
  }
  return v;
}

}  // namespace

TEST_CASE("Signed-rank distribution equals the enumeration of every sign pattern") {
  for (const int n : {1, 5, 9}) {
    std::vector<long> count(n * (n + 1) / 2 + 1, 0);
    for (long mask = 0; mask < (1L << n); ++mask) {
      long t = 0;
      for (int r = 1; r <= n; ++r) t += (mask >> (r - 1) & 1) ? r : 0;
      ++count[t];
    }
    long cum = 0;
    for (long t = 0; t < static_cast<long>(count.size()); ++t) {
      cum += count[t];
      CHECK(safeqp::SignedRankCdf(n, t) ==
            Approx(static_cast<double>(cum) / static_cast<double>(1L << n)).epsilon(1e-12));
    }
  }
}

TEST_CASE("Rank-sum distribution equals the enumeration of every arrangement") {
  const int m = 4, n = 5;  // every 4-subset of 9 positions holds the x's
  std::vector<long> count(m * n + 1, 0);
  long total = 0;
  for (int mask = 0; mask < (1 << (m + n)); ++mask) {
    if (__builtin_popcount(mask) != m) continue;
    // U = pairs (x, y) with the y before the x.
    long u = 0, ys = 0;
    for (int pos = 0; pos < m + n; ++pos) {
      if (mask >> pos & 1) {
        u += ys;
      } else {
        ++ys;
      }
    }
    ++count[u];
    ++total;
  }
  long cum = 0;
  for (long u = 0; u <= m * n; ++u) {
    cum += count[u];
    CHECK(safeqp::RankSumCdf(m, n, u) ==
          Approx(static_cast<double>(cum) / static_cast<double>(total)).epsilon(1e-12));
    // The distribution is symmetric: P(U <= u) = P(U >= mn - u).
    CHECK(safeqp::RankSumCdf(m, n, u) ==
          Approx(1 - safeqp::RankSumCdf(m, n, m * n - u - 1)).margin(1e-12));
  }
}

TEST_CASE("Ratio intervals contain the true ratio at least as often as their level says") {
  std::mt19937_64 rng(20261215);
  const int trials = 1500;
  for (const double truth : {0.8, 1.0, 1.3}) {
    for (const double spike_p : {0.0, 0.2}) {
      int paired_hits = 0, unpaired_hits = 0, paired_ok = 0;
      for (int k = 0; k < trials; ++k) {
        const std::vector<double> a = Timings(&rng, 15, 200.0, 0.05, spike_p);
        const std::vector<double> b = Timings(&rng, 15, 200.0 * truth, 0.05, spike_p);
        const RatioInterval p = PairedRatioInterval(a, b, 0.95);
        const RatioInterval u = UnpairedRatioInterval(a, b, 0.95);
        REQUIRE(u.ok);
        paired_ok += p.ok;
        paired_hits += p.lo <= truth && truth <= p.hi;
        unpaired_hits += u.lo <= truth && truth <= u.hi;
      }
      INFO("true ratio " << truth << ", spike probability " << spike_p);
      CHECK(paired_ok == trials);
      // The nominal 95 % less three binomial standard errors (0.017).
      CHECK(paired_hits >= 0.933 * trials);
      CHECK(unpaired_hits >= 0.933 * trials);
      // And not wildly conservative (an interval from 0 to infinity would pass the above).
      CHECK(paired_hits <= 0.99 * trials);
      CHECK(unpaired_hits <= 0.99 * trials);
    }
  }
}

TEST_CASE("Ratio estimate follows a known ratio and the interval narrows with more rounds") {
  std::mt19937_64 rng(7);
  const std::vector<double> a = Timings(&rng, 40, 100.0, 0.03, 0.1);
  const std::vector<double> b = Timings(&rng, 40, 125.0, 0.03, 0.1);
  const RatioInterval r = PairedRatioInterval(a, b);
  CHECK(r.ratio == Approx(1.25).epsilon(0.03));
  CHECK(r.lo < r.ratio);
  CHECK(r.ratio < r.hi);
  const RatioInterval r10 = PairedRatioInterval(std::vector<double>(a.begin(), a.begin() + 10),
                                                std::vector<double>(b.begin(), b.begin() + 10));
  CHECK(r10.hi / r10.lo > r.hi / r.lo);
}

TEST_CASE("Too few rounds give no interval and the verdict too noisy to tell") {
  // 5 pairs: the most extreme signed-rank interval covers 1 - 2/32 < 95 %.
  const std::vector<double> a = {1, 1, 1, 1, 1}, b = {2, 2, 2, 2, 2};
  const RatioInterval r = PairedRatioInterval(a, b, 0.95);
  CHECK_FALSE(r.ok);
  CHECK(Classify(r, 0.1, 0.03) == Verdict::kTooNoisy);
  CHECK_FALSE(IsRegression(r, 0.1, 0.03));
  // 6 pairs suffice (coverage 1 - 2/64).
  const std::vector<double> a6 = {1, 1.01, 0.99, 1, 1.02, 0.98};
  const std::vector<double> b6 = {2, 2.02, 1.98, 2.01, 2, 1.99};
  const RatioInterval r6 = PairedRatioInterval(a6, b6, 0.95);
  CHECK(r6.ok);
  CHECK(Classify(r6, 0.1, 0.03) == Verdict::kSlower);
  CHECK(IsRegression(r6, 0.1, 0.03));
  // A sample that is not a timing gives no interval.
  CHECK_FALSE(PairedRatioInterval({1, 2, 3, 4, 5, 6}, {1, 2, 3, 4, 5, 0}).ok);
  CHECK_FALSE(UnpairedRatioInterval({}, {1, 2}).ok);
}

TEST_CASE("A verdict is never slower or faster when the interval contains 1") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> end(0.5, 2.0);
  for (int k = 0; k < 20000; ++k) {
    RatioInterval r;
    r.ok = true;
    r.lo = end(rng);
    r.hi = end(rng);
    if (r.lo > r.hi) std::swap(r.lo, r.hi);
    r.ratio = std::sqrt(r.lo * r.hi);
    const double threshold = 0.1, resolution = 0.03;
    const Verdict v = Classify(r, threshold, resolution);
    if (r.lo <= 1 && 1 <= r.hi) {
      CHECK(v != Verdict::kSlower);
      CHECK(v != Verdict::kFaster);
      CHECK_FALSE(IsRegression(r, threshold, resolution));
    }
    if (v == Verdict::kSlower) CHECK(r.lo > 1 + resolution);
    if (v == Verdict::kSame) CHECK((r.lo >= 1 / 1.1 && r.hi <= 1.1));
    if (IsRegression(r, threshold, resolution)) CHECK(r.lo > 1 + threshold);
  }
}

TEST_CASE("Timings of one program under load are same or too noisy, never slower") {
  // Both sides from one distribution with load spikes: a false `slower` may
  // occur only as often as the interval misses on the high side (<= 2.5 %).
  std::mt19937_64 rng(11);
  int slower = 0, regression = 0;
  const int trials = 1000;
  for (int k = 0; k < trials; ++k) {
    const std::vector<double> a = Timings(&rng, 15, 300.0, 0.08, 0.3);
    const std::vector<double> b = Timings(&rng, 15, 300.0, 0.08, 0.3);
    const RatioInterval r = PairedRatioInterval(a, b);
    slower += Classify(r, 0.1, 0.03) == Verdict::kSlower;
    regression += IsRegression(r, 0.1, 0.03);
  }
  CHECK(slower <= 0.025 * trials);
  CHECK(regression <= 0.01 * trials);
}
