#include "safeqp/core/barrier.h"

#include <cmath>
#include <sstream>

namespace safeqp {

const EnumNames<MuFamily>& MuFamilyNames() {
  static const EnumNames<MuFamily> names = {{"inverse", MuFamily::kInverse},
                                            {"exponential", MuFamily::kExponential}};
  return names;
}

const EnumNames<AlphaFamily>& AlphaFamilyNames() {
  static const EnumNames<AlphaFamily> names = {{"linear", AlphaFamily::kLinear},
                                               {"cubic", AlphaFamily::kCubic}};
  return names;
}

const char* ToString(MuFamily f) { return EnumToString(MuFamilyNames(), f); }

const char* ToString(AlphaFamily f) { return EnumToString(AlphaFamilyNames(), f); }

namespace {
bool Finite(double v) { return std::isfinite(v); }
}  // namespace

bool BarrierParams::SameAs(const BarrierParams& o) const {
  auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  return same(D, o.D) && same(D_s, o.D_s) && mu == o.mu && same(mu_k, o.mu_k) && alpha == o.alpha &&
         same(alpha_c, o.alpha_c) && same(alpha_c3, o.alpha_c3);
}

Problems BarrierParams::Validate() const {
  Problems out;
  if (!Finite(D) || D <= 0) {
    out.push_back({"D", "must be a finite number > 0 (got " + ProblemNumber(D) + ")"});
  }
  if (!Finite(D_s) || D_s <= 0) {
    out.push_back({"D_s", "must be a finite number > 0 (got " + ProblemNumber(D_s) + ")"});
  } else if (Finite(D) && D > 0 && D_s <= D) {
    out.push_back({"D_s", "must be greater than D (got D_s = " + ProblemNumber(D_s) +
                              ", D = " + ProblemNumber(D) + ")"});
  }
  if (mu == MuFamily::kExponential && (!Finite(mu_k) || mu_k <= 0)) {
    out.push_back({"mu.k", "must be a finite number > 0 (got " + ProblemNumber(mu_k) + ")"});
  }
  if (!Finite(alpha_c) || alpha_c <= 0) {
    out.push_back(
        {"alpha_V.c", "must be a finite number > 0 (got " + ProblemNumber(alpha_c) + ")"});
  }
  if (alpha == AlphaFamily::kCubic && (!Finite(alpha_c3) || alpha_c3 < 0)) {
    out.push_back(
        {"alpha_V.c3", "must be a finite number >= 0 (got " + ProblemNumber(alpha_c3) + ")"});
  }
  return out;
}

}  // namespace safeqp
