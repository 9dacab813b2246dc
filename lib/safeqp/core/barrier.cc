#include "safeqp/core/barrier.h"

#include <cmath>
#include <sstream>

namespace safeqp {

const char* ToString(MuFamily f) {
  return f == MuFamily::kInverse ? "inverse" : "exponential";
}

const char* ToString(AlphaFamily f) {
  return f == AlphaFamily::kLinear ? "linear" : "cubic";
}

double BarrierParams::Mu(double s) const {
  switch (mu) {
    case MuFamily::kInverse:
      return 1.0 / (s + D_s);
    case MuFamily::kExponential:
      return std::exp(-mu_k * s) / D_s;
  }
  return 0.0;
}

double BarrierParams::Alpha(double r) const {
  switch (alpha) {
    case AlphaFamily::kLinear:
      return alpha_c * r;
    case AlphaFamily::kCubic:
      return alpha_c * r + alpha_c3 * r * r * r;
  }
  return 0.0;
}

double BarrierParams::Offset(double dist) const {
  const double mu0 = 1.0 / D_s;  // mu(0) for both families.
  return Alpha(Mu(dist - D_s) - mu0);
}

namespace {
bool Finite(double v) { return std::isfinite(v); }
std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}
}  // namespace

Problems BarrierParams::Validate() const {
  Problems out;
  if (!Finite(D) || D <= 0) {
    out.push_back({"D", "must be a finite number > 0 (got " + Num(D) + ")"});
  }
  if (!Finite(D_s) || D_s <= 0) {
    out.push_back({"D_s", "must be a finite number > 0 (got " + Num(D_s) + ")"});
  } else if (Finite(D) && D > 0 && D_s <= D) {
    out.push_back({"D_s", "must be greater than D (got D_s = " + Num(D_s) +
                              ", D = " + Num(D) + ")"});
  }
  if (mu == MuFamily::kExponential && (!Finite(mu_k) || mu_k <= 0)) {
    out.push_back({"mu.k", "must be a finite number > 0 (got " + Num(mu_k) + ")"});
  }
  if (!Finite(alpha_c) || alpha_c <= 0) {
    out.push_back({"alpha_V.c", "must be a finite number > 0 (got " + Num(alpha_c) + ")"});
  }
  if (alpha == AlphaFamily::kCubic && (!Finite(alpha_c3) || alpha_c3 < 0)) {
    out.push_back({"alpha_V.c3", "must be a finite number >= 0 (got " + Num(alpha_c3) + ")"});
  }
  return out;
}

}  // namespace safeqp
