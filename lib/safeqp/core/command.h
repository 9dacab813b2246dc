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
//
// Deadlock breaking (beyond the paper; simulation.deadlock_breaking, every
// agent): the command's v^c is modified before the safety filter sees it,
// the filter itself is untouched. At each control update, with v*_prev the
// agent's v* of the previous update, the agent is stuck when
// |v*_prev| < fraction |v^c|. After ceil(after / dt_control) consecutive stuck
// updates an episode starts: for round(hold / dt_control) updates (at least
// one each) v^c is rotated by theta sin(pi k / (K + 1)) at the k-th of the
// episode's K updates (in 3-D about the z axis: the x-y components), so v^c
// turns away and back without a jump (|dv^c/dt| grows by at most
// |v^c| |theta| pi / hold), then the stuck count restarts from 0:
//   right_hand  theta = -angle (clockwise: every agent veers to its right)
//   perturb     theta uniform in [-angle, angle], drawn per episode from
//               MixSeed(MixSeed(seed + agent index) + episode number)
//   keep_right  the right_hand episodes, and before any jam a right-hand bias:
//               with u = v^c / |v^c| and every neighbour (agent or obstacle)
//               j at r_j = p_j - p_i with |r_j| < range,
//                 W = sum_j max(0, u.r_j / |r_j|)^2 (1 - |r_j| / range)^2,
//               v^c is rotated by -angle min(1, W) (clockwise, as right_hand;
//               in 3-D about the z axis), then by the episode's rotation.
//               Agents that see one another ahead veer right early, as
//               pedestrians and reciprocal-velocity methods break the
//               symmetry of head-on encounters, so the crowd turns into a
//               roundabout instead of a jam. Only neighbours within `range`
//               are sensed (no coordination, no priorities: an ordering of
//               the agents would need a central arbiter the decentralised
//               setting does not have). W is Lipschitz in the positions: per
//               neighbour |dW/dr_j| <= 2 / |r_j| + 2 / range (finite while the
//               filter keeps |r_j| >= D), and the rotation is bounded by
//               angle, so v^c stays bounded and, with bounded agent speeds,
//               Lipschitz in time (the bias adds at most |v^c| angle
//               sum_j |dW/dr_j| |dr_j/dt| to |dv^c/dt|): the paper's assumption
//               on the primary command (bounded |v^c| and |dv^c/dt|) is the
//               only thing the rule has to keep, and the filter is untouched.
//               Why before the jam: a braked RPRF agent's reshaped set at
//               d_i = 0 is {A^r v <= 0} = {0} (A^r is a positive basis), so
//               once agents brake no command reaches them.
// All are reproducible from the simulation seed; |v^c| is unchanged.
#ifndef SAFEQP_CORE_COMMAND_H_
#define SAFEQP_CORE_COMMAND_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "safeqp/core/enum_names.h"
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

/// The deadlock-breaking rule applied to every agent's command (file comment).
/// Plain value type; rule none (the default) leaves v^c as the command gives it.
struct DeadlockBreaking {
  enum class Rule { kNone, kRightHand, kPerturb, kKeepRight };
  Rule rule = Rule::kNone;
  double angle = 0.7853981633974483;  ///< rad; in (0, pi).
  double after = 0.5;                 ///< s of stuck updates before an episode; > 0.
  double hold = 1.0;                  ///< s an episode lasts; > 0.
  double fraction = 0.05;             ///< |v*| < fraction |v^c| is stuck; in (0, 1).
  double range = 2.5;                 ///< m; keep_right only: sensing range of the bias; > 0.
  /// Paths "rule", "angle", ... relative to deadlock_breaking.
  Problems Validate() const;
};
/// Rule names as scenario files spell them ("none", "right_hand", "perturb",
/// "keep_right").
const EnumNames<DeadlockBreaking::Rule>& DeadlockRuleNames();
const char* ToString(DeadlockBreaking::Rule r);

/// Per-agent state of deadlock breaking (carried between control updates).
struct BreakingState {
  long stuck = 0;      ///< Consecutive stuck updates.
  long left = 0;       ///< Updates left of the current episode (0: none).
  long length = 0;     ///< Updates of the current episode.
  double theta = 0.0;  ///< Rotation of the current episode, rad.
  long episodes = 0;
};

/// Applies `b` to agent `agent`'s command v (dim entries, in place) at a control
/// update of period dt_control, with v*_prev the agent's previous v*. No allocation.
void ApplyDeadlockBreaking(const DeadlockBreaking& b, int dim, double dt_control,
                           std::uint64_t seed, int agent, const double* v_star_prev,
                           BreakingState* state, double* v);

/// keep_right's bias (file comment) on agent `i`'s command v (dim entries, in
/// place): `points` holds every agent and obstacle position (dim entries each),
/// `ids` the `count` ids of those within `b.range` of points[i] other than i
/// (in increasing id order: the sum's order). Returns the rotation applied, rad
/// (<= 0). Other rules: returns 0 and leaves v. No allocation.
double ApplyKeepRightBias(const DeadlockBreaking& b, int dim, int i, const double* points,
                          const int* ids, int count, double* v);

/// Command type and reference names as scenario files spell them.
const EnumNames<CommandSpec::Type>& CommandTypeNames();
const EnumNames<CommandSpec::Reference>& CommandReferenceNames();
const char* ToString(CommandSpec::Type t);
const char* ToString(CommandSpec::Reference r);

}  // namespace safeqp

#endif  // SAFEQP_CORE_COMMAND_H_
