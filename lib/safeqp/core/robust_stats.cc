#include "safeqp/core/robust_stats.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace safeqp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool AllPositive(const std::vector<double>& v) {
  for (double x : v) {
    if (!(x > 0) || !std::isfinite(x)) return false;
  }
  return !v.empty();
}

/// Counts of the signed-rank statistic: c[t] = subsets of {1..n} summing to t.
std::vector<double> SignedRankCounts(int n) {
  std::vector<double> c(static_cast<std::size_t>(n) * (n + 1) / 2 + 1, 0.0);
  c[0] = 1;
  long top = 0;
  for (int r = 1; r <= n; ++r) {
    top += r;
    for (long t = top; t >= r; --t) c[t] += c[t - r];
  }
  return c;
}

/// Counts of the Mann-Whitney statistic: c[u] = arrangements of m x's and n
/// y's with u (x, y) pairs in which y precedes x; the coefficients of the
/// q-binomial G(m, n) = q^n G(m - 1, n) + G(m, n - 1), G(0, n) = G(m, 0) = 1
/// (additions only, so the tail coefficients keep full relative precision).
std::vector<double> RankSumCounts(int m, int n) {
  std::vector<std::vector<double>> row(n + 1, std::vector<double>{1.0});  // G(0, j)
  for (int i = 1; i <= m; ++i) {
    std::vector<std::vector<double>> next(n + 1);
    next[0] = {1.0};
    for (int j = 1; j <= n; ++j) {
      std::vector<double> g(static_cast<std::size_t>(i) * j + 1, 0.0);
      const std::vector<double>& up = row[j];  // G(i - 1, j), shifted by j
      for (std::size_t u = 0; u < up.size(); ++u) g[u + j] += up[u];
      const std::vector<double>& left = next[j - 1];  // G(i, j - 1)
      for (std::size_t u = 0; u < left.size(); ++u) g[u] += left[u];
      next[j] = std::move(g);
    }
    row = std::move(next);
  }
  return row[n];
}

/// Largest k >= 1 with cdf(k - 1) <= alpha / 2 from the counts `c`; 0 when
/// even k = 1 fails.
long CriticalRank(const std::vector<double>& c, double level) {
  double total = 0;
  for (double x : c) total += x;
  const double half_alpha = (1 - level) / 2;
  double cum = 0;
  long k = 0;
  for (std::size_t t = 0; t < c.size(); ++t) {
    cum += c[t];
    if (cum / total > half_alpha * (1 + 1e-12)) break;
    k = static_cast<long>(t) + 1;
  }
  return k;
}

double Cdf(const std::vector<double>& c, long t) {
  if (t < 0) return 0;
  double total = 0, cum = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    total += c[i];
    if (static_cast<long>(i) <= t) cum += c[i];
  }
  return cum / total;
}

RatioInterval FromSorted(const std::vector<double>& sorted_logs, long k, RatioInterval r) {
  r.ratio = std::exp(Median(sorted_logs));
  const long m = static_cast<long>(sorted_logs.size());
  if (k >= 1 && k <= m + 1 - k) {
    r.lo = std::exp(sorted_logs[k - 1]);
    r.hi = std::exp(sorted_logs[m - k]);
    r.ok = true;
  } else {
    r.lo = 0;
    r.hi = kInf;
  }
  return r;
}

}  // namespace

double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  if (v.size() % 2 == 1) return v[h];
  const double upper = v[h];
  const double lower = *std::max_element(v.begin(), v.begin() + h);
  return 0.5 * (lower + upper);
}

double SignedRankCdf(int n, long t) { return Cdf(SignedRankCounts(n), t); }

double RankSumCdf(int m, int n, long u) { return Cdf(RankSumCounts(m, n), u); }

RatioInterval PairedRatioInterval(const std::vector<double>& base, const std::vector<double>& test,
                                  double level) {
  assert(base.size() == test.size());
  RatioInterval r;
  r.level = level;
  r.paired = true;
  r.n_base = static_cast<int>(base.size());
  r.n_test = static_cast<int>(test.size());
  r.hi = kInf;
  if (!AllPositive(base) || !AllPositive(test) || base.size() != test.size()) {
    r.ratio = kNaN;
    return r;
  }
  const int n = static_cast<int>(base.size());
  std::vector<double> d(n);
  for (int i = 0; i < n; ++i) d[i] = std::log(test[i]) - std::log(base[i]);
  std::vector<double> walsh;
  walsh.reserve(static_cast<std::size_t>(n) * (n + 1) / 2);
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) walsh.push_back(0.5 * (d[i] + d[j]));
  }
  std::sort(walsh.begin(), walsh.end());
  return FromSorted(walsh, CriticalRank(SignedRankCounts(n), level), r);
}

RatioInterval UnpairedRatioInterval(const std::vector<double>& base,
                                    const std::vector<double>& test, double level) {
  RatioInterval r;
  r.level = level;
  r.paired = false;
  r.n_base = static_cast<int>(base.size());
  r.n_test = static_cast<int>(test.size());
  r.hi = kInf;
  if (!AllPositive(base) || !AllPositive(test)) {
    r.ratio = kNaN;
    return r;
  }
  std::vector<double> diff;
  diff.reserve(base.size() * test.size());
  for (double b : base) {
    for (double t : test) diff.push_back(std::log(t) - std::log(b));
  }
  std::sort(diff.begin(), diff.end());
  return FromSorted(diff, CriticalRank(RankSumCounts(r.n_base, r.n_test), level), r);
}

Verdict Classify(const RatioInterval& r, double threshold, double resolution) {
  if (!r.ok) return Verdict::kTooNoisy;
  if (r.lo > 1 + resolution) return Verdict::kSlower;
  if (r.hi < 1 / (1 + resolution)) return Verdict::kFaster;
  if (r.lo >= 1 / (1 + threshold) && r.hi <= 1 + threshold) return Verdict::kSame;
  return Verdict::kTooNoisy;
}

bool IsRegression(const RatioInterval& r, double threshold, double resolution) {
  return Classify(r, threshold, resolution) == Verdict::kSlower && r.lo > 1 + threshold;
}

const char* ToString(Verdict v) {
  switch (v) {
    case Verdict::kFaster:
      return "faster";
    case Verdict::kSlower:
      return "slower";
    case Verdict::kSame:
      return "same";
    case Verdict::kTooNoisy:
      return "too noisy to tell";
  }
  return "too noisy to tell";
}

}  // namespace safeqp
