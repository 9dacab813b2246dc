// Primary controllers: the velocity command v^c an agent would follow without
// safety. All are pure functions of (t, p); immutable and thread-safe.
//
//   constant      v^c = v
//   tracking      v^c = -k (p - p^r(t)) + dp^r/dt(t)       (Sec. VI-C)
//     sinusoid:   p^r_a(t) = center_a + amplitude_a cos(2 pi t / period + phase_a)
//     circle:     p^r(t) = center + radius [cos(w t + phase), sin(w t + phase)], w = 2 pi / period
//                 (2-D; in 3-D the third axis stays at center_3)
//     waypoints:  piecewise-linear through (t_k, p_k), held before t_0 and after t_last
//   goto_goal     v^c = -k (p - goal), scaled down to |v^c| <= vmax; the agent
//                 has reached the goal when |p - goal| <= tolerance
#ifndef SAFEQP_CORE_COMMAND_H_
#define SAFEQP_CORE_COMMAND_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "safeqp/core/problem.h"

namespace safeqp {

/// Parameters of a primary controller. Plain value type.
struct CommandSpec {
  enum class Type { kConstant, kTracking, kGotoGoal };
  enum class Reference { kSinusoid, kCircle, kWaypoints };
  Type type = Type::kConstant;
  Eigen::VectorXd velocity;  ///< constant: v, m/s.
  // tracking
  Reference reference = Reference::kSinusoid;
  double gain = 1.0;                       ///< k, 1/s (tracking and goto_goal); > 0.
  Eigen::VectorXd center;                  ///< sinusoid / circle centre, m.
  Eigen::VectorXd amplitude;               ///< sinusoid amplitude per axis, m.
  Eigen::VectorXd phase;                   ///< sinusoid phase per axis, rad.
  double period = 15.0;                    ///< sinusoid / circle period, s; > 0.
  double radius = 1.0;                     ///< circle radius, m.
  double circle_phase = 0.0;               ///< circle phase, rad.
  std::vector<double> waypoint_times;      ///< strictly increasing, s.
  std::vector<Eigen::VectorXd> waypoints;  ///< m.
  // goto_goal
  Eigen::VectorXd goal;     ///< m.
  double vmax = 1.0;        ///< m/s; > 0.
  double tolerance = 0.05;  ///< m; > 0.

  /// Shapes and ranges for dimension `dim`; paths relative to the command.
  Problems Validate(int dim) const;
  /// v^c(t, p) into v (dim entries). No allocation.
  void Evaluate(double t, const double* p, double* v) const;
  /// Reference position p^r(t) (tracking only; dim entries).
  void ReferenceAt(double t, double* pr, double* dpr) const;
  /// True when the command has a goal (goto_goal) and p is within tolerance.
  bool AtGoal(const double* p) const;
  bool HasGoal() const { return type == Type::kGotoGoal; }
};

const char* ToString(CommandSpec::Type t);
const char* ToString(CommandSpec::Reference r);

}  // namespace safeqp

#endif  // SAFEQP_CORE_COMMAND_H_
