// The metrics of SPEC section 6, accumulated over a run by their own observer.
//
// The engine (core/simulator.h) feeds it, in this order per step t_k:
//   OnControl(t_k, ...)   after a control update: v*, v^c, d, status, QP iterations
//   OnStep(t_k, ...)      every step: positions, actual velocities, and each
//                         agent's nearest other agent or obstacle (from the
//                         step's k-d tree, or brute force in tests)
//   Finish(...)           once, with the final positions.
// Every reduction runs over agents in index order, so the figures do not
// depend on how the engine parallelised the per-agent work.
//
// Pair distances: the engine gives, per agent i, the nearest point j != i
// (agents and obstacles) among those closer than Threshold() (ties: smallest
// j), or none. Threshold() is +inf when the step is recorded (the trace stores
// the exact step minimum) and otherwise max(current minimum, D) before the
// first collision and the current minimum after it: a pair farther than that
// changes neither min_distance nor the collision verdict. The pair reported is
// the first in (i, j) order among those at the minimum, i < j, as a brute-force
// double loop over pairs finds it.
//
// Liveness. At a control update t_k agent i is *stuck* when
//   |v^c_i| > 0, |v*_i| < kDeadlockFraction |v^c_i|, its filter status is not
//   braking, and it is not at its goal (goto_goal commands; others have none);
// the test runs in the OnStep that follows OnControl at the same t_k, on the
// positions p(t_k). A stretch of consecutive stuck updates lasting at least
// kDeadlockTime (ceil(kDeadlockTime / dt_control) updates) is a deadlock:
// deadlock_start is the first such stretch's first t_k, deadlock_time sums
// the stretches' lengths (updates x dt_control), deadlocked_at_end counts the
// agents whose deadlock lasts to the last update. Braked agents (v* = 0 by the
// braking rule) are counted apart, in braked_agents.
//
// Per-agent parts. OnControl and OnStep are each a loop over the agents
// (ControlAgent / StepAgent, which touch agent i's state only) followed by a
// reduction (EndControl / EndStep). An engine may run the per-agent parts
// itself, concurrently for distinct agents, each thread into its own
// StepPartial: a StepPartial holds only reductions that are exact under any
// grouping (minima with their index order, maxima, integer sums), and the one
// floating-point sum (the command deviation) is kept per agent and added in
// agent order by EndControl, so the figures are bitwise those of OnControl and
// OnStep whatever the split.
//
// Thread safety: OnControl, OnStep, BeginControl, EndControl, EndStep and
// Finish from one thread; ControlAgent and StepAgent concurrently for distinct
// agents between BeginControl (or a step without control) and EndStep.
#ifndef SAFEQP_CORE_RUN_METRICS_H_
#define SAFEQP_CORE_RUN_METRICS_H_

#include <cstdint>
#include <vector>

#include "safeqp/core/simulator.h"

namespace safeqp {

/// |v*| below this fraction of |v^c| counts as stuck (SPEC section 6's stall fraction).
constexpr double kDeadlockFraction = 0.05;
/// A stuck stretch at least this long is a deadlock, s.
constexpr double kDeadlockTime = 1.0;

class RunMetrics {
 public:
  /// For `world` with control period `dt_control` (s); `summary` receives the
  /// figures and must outlive the observer.
  RunMetrics(const SimWorld& world, double dt_control, RunSummary* summary);

  /// Largest pair distance that can still change a metric at the next step
  /// (see file comment); `recorded` asks for the exact step minimum.
  double Threshold(bool recorded) const;

  /// A control update at t: arrays are agents x dim (v*, v^c) or agents.
  void OnControl(double t, const double* v_star, const double* v_c, const std::int8_t* status,
                 const int* iterations);

  /// Step t: positions p and actual velocities v (agents x dim), v* held;
  /// nearest_d2[i] / nearest[i] the squared distance and index of agent i's
  /// nearest point within Threshold() (-1 for none; obstacles are numbered
  /// agents + k). Returns the step's smallest pair distance found (NaN when
  /// none).
  double OnStep(double t, const double* p, const double* v, const double* v_star,
                const double* nearest_d2, const int* nearest);

  /// Finishes the summary: means, maxima, final positions.
  void Finish(const double* p);

  /// One thread's share of a step's reductions (see file comment).
  struct StepPartial {
    double best2;  // smallest nearest_d2 and its pair (a < b), first in (a, b) order
    int pi, pj;
    double max_tracking_error;
    long evaluations, iterations_sum;
    int max_iterations;
    long status_counts[kNumFilterStatuses];
    StepPartial() { Reset(); }
    void Reset();
  };
  /// A control update at t begins (before its ControlAgent calls).
  void BeginControl(double t);
  /// Agent i's part of OnControl: v_star, v_c its dim entries.
  void ControlAgent(int i, const double* v_star, const double* v_c, std::int8_t status,
                    int iterations, StepPartial* part);
  /// Ends the control update begun by BeginControl; parts[0..count) are the partials
  /// its ControlAgent calls wrote.
  void EndControl(const StepPartial* parts, int count);
  /// Agent i's part of OnStep: p, v, v_star its dim entries, its nearest point.
  void StepAgent(int i, double t, const double* p, const double* v, const double* v_star,
                 double nearest_d2, int nearest, StepPartial* part);
  /// Ends step t (after EndControl when the step had a control update); returns the
  /// step's smallest pair distance (NaN when none), as OnStep.
  double EndStep(double t, const StepPartial* parts, int count);

 private:
  std::string PairName(int i, int j) const;

  const SimWorld& world_;
  double dtc_;
  RunSummary* sum_;
  int na_, n_;
  long updates_ = 0;
  double deviation_sum_ = 0.0;
  long iterations_sum_ = 0;
  std::vector<double> prev_v_star_;
  long deadlock_updates_;            // ceil(kDeadlockTime / dt_control)
  bool control_pending_ = false;     // OnControl ran at this step's t
  double control_t_ = 0.0;           // its t_k
  std::vector<char> stuck_;          // per agent: stuck by v*, v^c, status at t_k
  std::vector<long> stuck_run_;      // per agent: consecutive stuck updates
  std::vector<double> stuck_since_;  // per agent: t of the stretch's first update
  std::vector<double> deviation_;    // per agent: |v* - v^c| at the current update
};

}  // namespace safeqp

#endif  // SAFEQP_CORE_RUN_METRICS_H_
