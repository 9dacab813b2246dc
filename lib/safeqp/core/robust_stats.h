// Distribution-free statistics of timing samples: the ratio of two timings
// with a rank-based confidence interval, and the verdict `safeqp bench`
// gives for it.
//
// Timings are compared on the log scale: if test = ratio x base x noise, the
// log samples differ by the shift log(ratio). The shift is estimated by
// Hodges-Lehmann and bounded by the interval that inverts a rank test, so
// neither the noise's distribution nor its scale has to be known:
//
//   paired (rounds of A and B interleaved, pair i measured at the same time):
//     d_i = log(test_i / base_i); estimate = median of the Walsh averages
//     (d_i + d_j) / 2, i <= j; interval [W_(k), W_(M+1-k)] of the M = n(n+1)/2
//     sorted Walsh averages, k the largest integer with P(T < k) <= (1 -
//     level) / 2 for the Wilcoxon signed-rank statistic T (exact distribution).
//     Exact when the d_i are independent and symmetric about the true shift.
//   unpaired (a baseline measured at another time):
//     D_ij = log(test_j) - log(base_i); estimate = median of the m n D_ij;
//     interval [D_(k), D_(mn+1-k)], k the largest integer with P(U < k) <=
//     (1 - level) / 2 for the Mann-Whitney statistic U (exact distribution).
//     Exact when both samples come from one distribution up to the shift.
//
// The ratio, its interval and its verdict are exp() of those. All functions
// are pure and thread-safe.
#ifndef SAFEQP_CORE_ROBUST_STATS_H_
#define SAFEQP_CORE_ROBUST_STATS_H_

#include <string>
#include <vector>

namespace safeqp {

/// Median of `v` (the mean of the two middle values for an even count); NaN
/// when empty.
double Median(std::vector<double> v);

/// Ratio test / base with its confidence interval.
struct RatioInterval {
  double ratio = 0;  ///< Hodges-Lehmann estimate of test / base.
  double lo = 0;     ///< Lower end of the interval (0 when !ok).
  double hi = 0;     ///< Upper end (+inf when !ok).
  double level = 0;  ///< Nominal coverage, e.g. 0.95.
  int n_base = 0, n_test = 0;
  bool paired = false;
  /// False when there are too few samples for an interval at `level` (e.g.
  /// fewer than 6 pairs at 95 %) or a sample is not finite and positive.
  bool ok = false;
};

/// Paired comparison: base[i] and test[i] were measured as a pair (same
/// round). Requires base.size() == test.size(); 0 < level < 1.
RatioInterval PairedRatioInterval(const std::vector<double>& base, const std::vector<double>& test,
                                  double level = 0.95);

/// Unpaired comparison of two independent samples; 0 < level < 1.
RatioInterval UnpairedRatioInterval(const std::vector<double>& base,
                                    const std::vector<double>& test, double level = 0.95);

/// P(T <= t) for the Wilcoxon signed-rank statistic of n pairs under the null
/// (exact: subsets of {1..n} with rank sum <= t over 2^n).
double SignedRankCdf(int n, long t);
/// P(U <= u) for the Mann-Whitney statistic of samples of m and n under the
/// null (exact: the q-binomial coefficient's coefficients over C(m+n, m)).
double RankSumCdf(int m, int n, long u);

/// What a ratio of timings says (test / base > 1: test is slower).
enum class Verdict { kFaster, kSlower, kSame, kTooNoisy };

/// `slower`     the interval lies above 1 + resolution;
/// `faster`     the interval lies below 1 / (1 + resolution);
/// `same`       otherwise, when the interval lies within [1/(1+threshold), 1+threshold];
/// `too noisy`  otherwise (including !ok).
/// So an interval that contains 1 is never `slower` or `faster`, and one that
/// excludes 1 by less than the resolution (differences of that size appear
/// between two processes of one binary) is not either. Requires
/// 0 <= resolution <= threshold.
Verdict Classify(const RatioInterval& r, double threshold, double resolution);

/// A confident regression beyond the threshold: `slower` with the whole
/// interval above 1 + threshold.
bool IsRegression(const RatioInterval& r, double threshold, double resolution);

/// "faster", "slower", "same", "too noisy to tell".
const char* ToString(Verdict v);

}  // namespace safeqp

#endif  // SAFEQP_CORE_ROBUST_STATS_H_
