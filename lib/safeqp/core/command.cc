#include "safeqp/core/command.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "safeqp/core/actuation.h"

namespace safeqp {

namespace {
constexpr double kTwoPi = 6.283185307179586;

void CheckVec(const Eigen::VectorXd& v, int dim, const std::string& path, Problems* out) {
  if (v.size() != dim) {
    out->push_back(
        {path, "must have " + std::to_string(dim) + " entries; got " + std::to_string(v.size())});
  } else if (!v.allFinite()) {
    out->push_back({path, "entries must be finite numbers"});
  }
}
void CheckPositive(double x, const std::string& path, Problems* out) {
  if (!std::isfinite(x) || x <= 0) out->push_back({path, "must be a finite number > 0"});
}
}  // namespace

const EnumNames<CommandSpec::Type>& CommandTypeNames() {
  static const EnumNames<CommandSpec::Type> names = {{"constant", CommandSpec::Type::kConstant},
                                                     {"tracking", CommandSpec::Type::kTracking},
                                                     {"goto_goal", CommandSpec::Type::kGotoGoal}};
  return names;
}

const EnumNames<CommandSpec::Reference>& CommandReferenceNames() {
  static const EnumNames<CommandSpec::Reference> names = {
      {"sinusoid", CommandSpec::Reference::kSinusoid},
      {"circle", CommandSpec::Reference::kCircle},
      {"waypoints", CommandSpec::Reference::kWaypoints}};
  return names;
}

const char* ToString(CommandSpec::Type t) { return EnumToString(CommandTypeNames(), t); }

const char* ToString(CommandSpec::Reference r) { return EnumToString(CommandReferenceNames(), r); }

Problems CommandSpec::Validate(int dim) const {
  Problems out;
  switch (type) {
    case Type::kConstant:
      CheckVec(velocity, dim, "velocity", &out);
      break;
    case Type::kTracking:
      CheckPositive(gain, "gain", &out);
      switch (reference) {
        case Reference::kSinusoid:
          CheckVec(center, dim, "reference.center", &out);
          CheckVec(amplitude, dim, "reference.amplitude", &out);
          CheckVec(phase, dim, "reference.phase", &out);
          CheckPositive(period, "reference.period", &out);
          break;
        case Reference::kCircle:
          CheckVec(center, dim, "reference.center", &out);
          CheckPositive(period, "reference.period", &out);
          CheckPositive(radius, "reference.radius", &out);
          if (!std::isfinite(circle_phase)) out.push_back({"reference.phase", "must be finite"});
          break;
        case Reference::kWaypoints:
          if (waypoints.empty() || waypoints.size() != waypoint_times.size()) {
            out.push_back({"reference.points", "needs at least one point, each with a time"});
          }
          for (size_t k = 0; k < waypoints.size(); ++k) {
            CheckVec(waypoints[k], dim, "reference.points[" + std::to_string(k) + "].position",
                     &out);
            if (k >= waypoint_times.size()) continue;  // reported above: a point without a time
            if (!std::isfinite(waypoint_times[k]) ||
                (k > 0 && !(waypoint_times[k] > waypoint_times[k - 1]))) {
              out.push_back({"reference.points[" + std::to_string(k) + "].t",
                             "times must be finite and strictly increasing"});
            }
          }
          break;
      }
      break;
    case Type::kGotoGoal:
      CheckVec(goal, dim, "goal", &out);
      CheckPositive(gain, "gain", &out);
      CheckPositive(vmax, "vmax", &out);
      CheckPositive(tolerance, "tolerance", &out);
      break;
  }
  return out;
}

void CommandSpec::ReferenceAt(double t, double* pr, double* dpr) const {
  const int n = static_cast<int>(center.size() > 0 ? center.size()
                                                   : (waypoints.empty() ? 0 : waypoints[0].size()));
  switch (reference) {
    case Reference::kSinusoid: {
      const double w = kTwoPi / period;
      for (int a = 0; a < n; ++a) {
        pr[a] = center[a] + amplitude[a] * std::cos(w * t + phase[a]);
        dpr[a] = -amplitude[a] * w * std::sin(w * t + phase[a]);
      }
      return;
    }
    case Reference::kCircle: {
      const double w = kTwoPi / period;
      const double c = std::cos(w * t + circle_phase), s = std::sin(w * t + circle_phase);
      for (int a = 0; a < n; ++a) {
        pr[a] = center[a];
        dpr[a] = 0.0;
      }
      pr[0] += radius * c;
      pr[1] += radius * s;
      dpr[0] = -radius * w * s;
      dpr[1] = radius * w * c;
      return;
    }
    case Reference::kWaypoints: {
      const size_t K = waypoints.size();
      if (t <= waypoint_times[0] || K == 1) {
        for (int a = 0; a < n; ++a)
          pr[a] = waypoints[t <= waypoint_times[0] ? 0 : K - 1][a], dpr[a] = 0.0;
        return;
      }
      if (t >= waypoint_times[K - 1]) {
        for (int a = 0; a < n; ++a) pr[a] = waypoints[K - 1][a], dpr[a] = 0.0;
        return;
      }
      size_t k = 0;
      while (k + 1 < K && waypoint_times[k + 1] <= t) ++k;
      const double span = waypoint_times[k + 1] - waypoint_times[k];
      const double s = (t - waypoint_times[k]) / span;
      for (int a = 0; a < n; ++a) {
        pr[a] = waypoints[k][a] + s * (waypoints[k + 1][a] - waypoints[k][a]);
        dpr[a] = (waypoints[k + 1][a] - waypoints[k][a]) / span;
      }
      return;
    }
  }
}

void CommandSpec::Evaluate(double t, const double* p, double* v) const {
  switch (type) {
    case Type::kConstant:
      for (int a = 0; a < velocity.size(); ++a) v[a] = velocity[a];
      return;
    case Type::kTracking: {
      double pr[8], dpr[8];
      ReferenceAt(t, pr, dpr);
      const int n = static_cast<int>(center.size() > 0 ? center.size() : waypoints[0].size());
      for (int a = 0; a < n; ++a) v[a] = -gain * (p[a] - pr[a]) + dpr[a];
      return;
    }
    case Type::kGotoGoal: {
      const int n = static_cast<int>(goal.size());
      double norm2 = 0.0;
      for (int a = 0; a < n; ++a) {
        v[a] = -gain * (p[a] - goal[a]);
        norm2 += v[a] * v[a];
      }
      const double norm = std::sqrt(norm2);
      if (norm > vmax) {
        for (int a = 0; a < n; ++a) v[a] *= vmax / norm;
      }
      return;
    }
  }
}

bool CommandSpec::AtGoal(const double* p) const {
  if (type != Type::kGotoGoal) return false;
  double d2 = 0.0;
  for (int a = 0; a < goal.size(); ++a) d2 += (p[a] - goal[a]) * (p[a] - goal[a]);
  return std::sqrt(d2) <= tolerance;
}

const EnumNames<DeadlockBreaking::Rule>& DeadlockRuleNames() {
  static const EnumNames<DeadlockBreaking::Rule> names = {
      {"none", DeadlockBreaking::Rule::kNone},
      {"right_hand", DeadlockBreaking::Rule::kRightHand},
      {"perturb", DeadlockBreaking::Rule::kPerturb},
      {"keep_right", DeadlockBreaking::Rule::kKeepRight}};
  return names;
}

const char* ToString(DeadlockBreaking::Rule r) { return EnumToString(DeadlockRuleNames(), r); }

Problems DeadlockBreaking::Validate() const {
  Problems out;
  if (!(angle > 0.0 && angle < kTwoPi / 2)) {
    out.push_back({"angle", "must be in (0, pi) rad (got " + std::to_string(angle) + ")"});
  }
  CheckPositive(after, "after", &out);
  CheckPositive(hold, "hold", &out);
  if (rule == Rule::kKeepRight && !(std::isfinite(range) && range > 0.0)) {
    out.push_back({"range", "must be a finite number > 0 (m; got " + std::to_string(range) + ")"});
  }
  if (!(fraction > 0.0 && fraction < 1.0)) {
    out.push_back({"fraction", "must be in (0, 1) (got " + std::to_string(fraction) + ")"});
  }
  return out;
}

void ApplyDeadlockBreaking(const DeadlockBreaking& b, int dim, double dt_control,
                           std::uint64_t seed, int agent, const double* v_star_prev,
                           BreakingState* st, double* v) {
  if (b.rule == DeadlockBreaking::Rule::kNone) return;
  if (st->left == 0) {
    double vs2 = 0.0, vc2 = 0.0;
    for (int a = 0; a < dim; ++a) {
      vs2 += v_star_prev[a] * v_star_prev[a];
      vc2 += v[a] * v[a];
    }
    const bool stuck = vc2 > 0.0 && std::sqrt(vs2) < b.fraction * std::sqrt(vc2);
    st->stuck = stuck ? st->stuck + 1 : 0;
    // `after` and `hold` in whole control updates (the 1e-9 absorbs rounding).
    const long after = std::max(1L, static_cast<long>(std::ceil(b.after / dt_control - 1e-9)));
    if (st->stuck < after) return;
    ++st->episodes;
    st->stuck = 0;
    st->length = std::max(1L, std::lround(b.hold / dt_control));
    st->left = st->length;
    if (b.rule != DeadlockBreaking::Rule::kPerturb) {  // right_hand, keep_right
      st->theta = -b.angle;
    } else {
      const std::uint64_t x = MixSeed(MixSeed(seed + static_cast<std::uint64_t>(agent)) +
                                      static_cast<std::uint64_t>(st->episodes));
      const double u = static_cast<double>(x >> 11) * 0x1.0p-53;  // [0, 1)
      st->theta = (2.0 * u - 1.0) * b.angle;
    }
  }
  // theta sin(pi k / (length + 1)) at the k-th update of the episode: v^c turns
  // away and back without a jump.
  const long k = st->length - st->left + 1;
  --st->left;
  const double phi = st->theta * std::sin(kTwoPi / 2 * k / (st->length + 1));
  const double c = std::cos(phi), s = std::sin(phi);
  const double x = v[0], y = v[1];
  v[0] = c * x - s * y;
  v[1] = s * x + c * y;
}

double ApplyKeepRightBias(const DeadlockBreaking& b, int dim, int i, const double* points,
                          const int* ids, int count, double* v) {
  if (b.rule != DeadlockBreaking::Rule::kKeepRight) return 0.0;
  double vn2 = 0.0;
  for (int a = 0; a < dim; ++a) vn2 += v[a] * v[a];
  if (!(vn2 > 0.0)) return 0.0;
  const double inv_vn = 1.0 / std::sqrt(vn2);
  const double* pi = points + static_cast<std::size_t>(i) * dim;
  double W = 0.0;
  for (int q = 0; q < count; ++q) {
    const double* pj = points + static_cast<std::size_t>(ids[q]) * dim;
    double r2 = 0.0, ur = 0.0;
    for (int a = 0; a < dim; ++a) {
      const double r = pj[a] - pi[a];
      r2 += r * r;
      ur += v[a] * r;
    }
    const double dist = std::sqrt(r2);
    if (!(dist > 0.0) || dist >= b.range || ur <= 0.0) continue;
    const double c = ur * inv_vn / dist;
    const double s = 1.0 - dist / b.range;
    W += c * c * s * s;
  }
  const double phi = -b.angle * std::min(1.0, W);
  if (phi == 0.0) return 0.0;
  const double c = std::cos(phi), s = std::sin(phi);
  const double x = v[0], y = v[1];
  v[0] = c * x - s * y;
  v[1] = s * x + c * y;
  return phi;
}

}  // namespace safeqp
