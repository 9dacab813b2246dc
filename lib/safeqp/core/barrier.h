// Barrier functions of SPEC section 2.
//
//   V(pt) = mu(|pt| - D_s),  mu in class M^-C (strictly decreasing, strictly
//   convex, mu -> 0 and mu' -> 0 at infinity);  alpha_V in class K^e.
//   Constraint offset of one neighbour: a_j = alpha_V(V(pt_ij) - mu(0))
//   [eq.QP2.conventional.ai].
//
// mu families (s = |pt| - D_s, in metres):
//   inverse:      mu(s) = 1 / (s + D_s)             so V = 1/|pt| (the paper's)
//   exponential:  mu(s) = exp(-k s) / D_s           k > 0 in 1/m; mu(0) = 1/D_s
// alpha_V families (argument r = V - mu(0), in 1/m; result in m/s):
//   linear:       alpha_V(r) = c r                  c > 0 (the paper's)
//   cubic:        alpha_V(r) = c r + c3 r^3         c > 0, c3 >= 0
#ifndef SAFEQP_CORE_BARRIER_H_
#define SAFEQP_CORE_BARRIER_H_

#include <cmath>
#include <string>

#include "safeqp/core/enum_names.h"
#include "safeqp/core/problem.h"

namespace safeqp {

/// Family of mu (see file comment).
enum class MuFamily { kInverse, kExponential };
/// Family of alpha_V (see file comment).
enum class AlphaFamily { kLinear, kCubic };

/// Safety distances and barrier shape shared by every filter of a scenario.
/// Plain value type; copyable; thread-safe to share.
struct BarrierParams {
  double D = 0.6;     ///< Safety distance, m; D > 0.
  double D_s = 0.65;  ///< Safety margin, m; D_s > D.
  MuFamily mu = MuFamily::kInverse;
  double mu_k = 1.0;  ///< Decay rate of the exponential family, 1/m; > 0.
  AlphaFamily alpha = AlphaFamily::kLinear;
  double alpha_c = 1.0;   ///< Linear gain c, (m/s) m; > 0.
  double alpha_c3 = 0.0;  ///< Cubic gain c3 (cubic family only); >= 0.

  /// mu(s) for s > -D_s.
  double Mu(double s) const;
  /// alpha_V(r).
  double Alpha(double r) const;
  /// alpha_V(V(pt) - mu(0)) for a distance |pt| = dist > 0.
  double Offset(double dist) const;
  /// Every problem with the parameters (paths: "D", "D_s", "mu.k", ...).
  Problems Validate() const;
  /// Every field equal to `o`'s (NaN equal to NaN). A field added to this
  /// struct must be added here.
  bool SameAs(const BarrierParams& o) const;
};

/// Names of the families as scenario files spell them ("inverse", "linear", ...).
const EnumNames<MuFamily>& MuFamilyNames();
const EnumNames<AlphaFamily>& AlphaFamilyNames();
/// Name of a family as used in scenario files.
const char* ToString(MuFamily f);
const char* ToString(AlphaFamily f);

// Inline: the filters and the culling evaluate these for every neighbour row.
inline double BarrierParams::Mu(double s) const {
  return mu == MuFamily::kInverse ? 1.0 / (s + D_s) : std::exp(-mu_k * s) / D_s;
}

inline double BarrierParams::Alpha(double r) const {
  return alpha == AlphaFamily::kLinear ? alpha_c * r : alpha_c * r + alpha_c3 * r * r * r;
}

inline double BarrierParams::Offset(double dist) const {
  const double mu0 = 1.0 / D_s;  // mu(0) for both families.
  return Alpha(Mu(dist - D_s) - mu0);
}

}  // namespace safeqp

#endif  // SAFEQP_CORE_BARRIER_H_
