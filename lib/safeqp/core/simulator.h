// Fixed-step simulation of agents driven by safety filters through their
// actuation models, with the metrics of SPEC section 6.
//
// Step order (RVO2's two phases: every agent decides from the same snapshot,
// then every agent moves). With N = round(duration / dt) steps, control every
// c = round(dt_control / dt) steps and t_k = k dt:
//
//   for each agent i: p_i = p_i(0), z_i = z_i(0), v*_i = 0, filter state reset
//   for k = 0 .. N:
//     (a) sense:     k-d tree over the snapshot {p_j} + obstacles
//     (b) filter:    if k % c == 0 and k < N (sampled-data control update), for each
//                    agent i in parallel: v^c_i = command_i(t_k, p_i), then the
//                    deadlock-breaking rule on v^c_i (core/command.h; v*_i of t_{k-1});
//                    v*_i, d_i, status_i = filter(p_i, neighbours of i, v^c_i, state_i)
//                    with the neighbours chosen by exact culling (core/neighbor_culling.h:
//                    the answer with every other agent and obstacle)
//     outputs:       for each agent i in parallel: v_i = g_i(z_i, v*_i), and the nearest
//                    other point within the metrics' threshold (core/run_metrics.h)
//     (d) metrics:   RunMetrics at t_k (distances, |v_i - v*_i|, the control update's figures)
//     (e) record:    frame k if k % record_every == 0 or k == N
//     if k == N or cancelled: stop
//     (c) integrate: for each agent i in parallel: (p_i, z_i) = step_dt(p_i, z_i, v*_i)
//                    (v* held, ZOH; exact for linear models, RK4 otherwise)
//     if any p_i or z_i is not finite: stop with status non_finite (first such agent, t_{k+1})
//
// The engine runs this as two parallel phases per step: (a), then one pass in
// which each agent does its own part of (b), the outputs, (d) and (c) in that
// order, (c) into next-state buffers that become the state after (e) and the
// stop test (so every agent reads the same snapshot, and a stopped run keeps
// t_k's state). Two phases instead of five keep the threads busy: each phase
// ends at a barrier, and a serial section between phases is where a waiting
// worker would fall asleep. Every agent's result depends only on the snapshot
// and its own state, and every reduction is exact under any split (minima with
// an index order, maxima, integer sums; the one floating-point sum, of the
// command deviation, is added in agent order: core/run_metrics.h), so results
// are bitwise the same for every thread count. v* is held between control updates. A run never
// throws: outcomes (collision, braking, infeasible QP, non-finite state, interruption) are in
// RunSummary. After the first step a run allocates only when a metric's pair name changes (beyond
// std::string's inline buffer), a near cache is refilled with more points than it ever held,
// or the trace sink does.
#ifndef SAFEQP_CORE_SIMULATOR_H_
#define SAFEQP_CORE_SIMULATOR_H_

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "safeqp/core/actuation.h"
#include "safeqp/core/command.h"
#include "safeqp/core/neighbor_culling.h"
#include "safeqp/core/problem.h"
#include "safeqp/core/run_status.h"
#include "safeqp/core/safety_filter.h"

namespace safeqp {

/// Timing of a run. Plain value type.
struct SimulationConfig {
  double dt = 1e-3;          ///< Integration step, s; > 0.
  double dt_control = 1e-3;  ///< Control period, s; an integer multiple of dt.
  double duration = 12.0;    ///< s; > 0.
  std::uint64_t seed = 1;    ///< Drives per-agent actuation uncertainty.
  int record_every = 1;      ///< Record every k-th step (decimation); >= 1.
  CullingConfig culling;     ///< Which neighbours each filter evaluation sees.
  /// Applied to every agent's v^c before its filter (core/command.h).
  DeadlockBreaking deadlock_breaking;
  /// Paths "dt", "dt_control", "duration", "record_every", "culling.*",
  /// "deadlock_breaking.*".
  Problems Validate() const;
  /// Number of steps N and control stride c (valid config only).
  long Steps() const;
  int ControlStride() const;
};

/// One agent as simulated.
struct SimAgent {
  std::string name;
  std::shared_ptr<const ActuationModel> model;
  Eigen::VectorXd p0;  ///< Initial position, m.
  Eigen::VectorXd z0;  ///< Initial actuation state (model->state_dim() entries).
  CommandSpec command;
};

/// Everything that is simulated except the filter.
struct SimWorld {
  int dim = 2;
  double D = 0.6;  ///< Safety distance used by the collision metrics, m.
  std::vector<SimAgent> agents;
  std::vector<std::string> obstacle_names;
  std::vector<double> obstacles;  ///< num_obstacles x dim, row-major.
  int num_obstacles() const { return static_cast<int>(obstacle_names.size()); }
};

/// Static description of a trace, given to TraceSink::Begin.
struct TraceInfo {
  std::string run_name;  ///< The filter's name.
  int dim = 2;
  int num_agents = 0;
  std::vector<std::string> agent_names;
  std::vector<int> state_dims;  ///< Actuation state size per agent.
  int total_state = 0;          ///< Sum of state_dims.
  double dt = 0, dt_control = 0;
  int record_every = 1;
  long expected_frames = 0;  ///< Frames of a complete run.
};

/// One recorded instant; arrays are valid only during TraceSink::Record.
/// Per-agent arrays are agent-major (agent i's vector at i * dim).
struct TraceFrame {
  double t = 0;
  const double* p = nullptr;             ///< num_agents x dim, m.
  const double* v = nullptr;             ///< Actual velocity, m/s.
  const double* v_star = nullptr;        ///< Safe velocity reference, m/s.
  const double* v_c = nullptr;           ///< Command, m/s.
  const double* d = nullptr;             ///< d_i, num_agents.
  const std::int8_t* status = nullptr;   ///< FilterStatus, num_agents.
  const std::int32_t* active = nullptr;  ///< num_agents x kMaxQpVars, -1 padded.
  const double* z = nullptr;             ///< Actuation states, concatenated (total_state).
  double min_distance = 0;               ///< Smallest pair distance at t, m.
};

/// Number of FilterStatus values (kSolverFailure is the last).
constexpr int kNumFilterStatuses = static_cast<int>(FilterStatus::kSolverFailure) + 1;

/// Metrics of one run (SPEC section 6) and how it ended.
struct RunSummary {
  std::string run_name;
  RunStatus status = RunStatus::kCompleted;  ///< Never kBadInput here.
  std::string message;                       ///< Detail for a status other than completed.
  double end_time = 0;                       ///< Last simulated time, s.
  long steps = 0;                            ///< Integration steps taken.
  double dt = 0, dt_control = 0;
  double min_distance = 0;  ///< m, over every step and pair.
  double min_distance_time = 0;
  std::string min_distance_pair;              ///< "a1-obstacle p2"
  bool collision = false;                     ///< min_distance < D.
  double first_collision_time = 0;            ///< NaN when no collision.
  std::string collision_pair;                 ///< "" when no collision.
  double max_vstar_rate = 0;                  ///< max |dv*| / dt_control, m/s^2.
  double max_tracking_error = 0;              ///< max |v - v*|, m/s.
  double mean_command_deviation = 0;          ///< mean |v* - v^c| over agents and updates, m/s.
  std::vector<double> agent_max_vstar_rate;   ///< Per agent, m/s^2.
  std::vector<double> vstar_rate_peak_time;   ///< Per agent: control time t_k of that peak, s.
  std::vector<double> final_position;         ///< agents x dim at end_time, m.
  std::vector<double> vstar_total_variation;  ///< Per agent, m/s.
  std::vector<double> braking_time;           ///< Per agent, s; NaN when never braking.
  std::vector<double> stall_time;             ///< Per agent, s.
  std::vector<double> time_to_goal;           ///< Per agent, s; NaN when no goal or not reached.
  /// Liveness (core/run_metrics.h: kDeadlockFraction, kDeadlockTime). Per agent:
  /// start of the first deadlock (s; NaN when none) and the time spent deadlocked (s).
  std::vector<double> deadlock_start;
  std::vector<double> deadlock_time;
  long deadlocked_agents = 0;  ///< Agents deadlocked at some time.
  long deadlocked_at_end = 0;  ///< Agents whose deadlock lasts to the last control update.
  long braked_agents = 0;      ///< Agents that braked at some time (FilterStatus::kBraking).
  long goal_agents = 0;        ///< Agents with a goal (goto_goal commands).
  long reached_goal = 0;       ///< Agents with a goal that reached it.
  long qp_evaluations = 0;
  double qp_mean_iterations = 0;
  int qp_max_iterations = 0;
  /// Per FilterStatus over all evaluations, indexed by its value.
  std::array<long, kNumFilterStatuses> status_counts{};
  /// Exact culling (core/neighbor_culling.h): evaluations that needed more than
  /// the near set's test, that fell back to every neighbour, and the mean
  /// number of neighbour rows an evaluation was given.
  long culling_fallbacks = 0;
  long culling_full_fallbacks = 0;
  double culling_mean_rows = 0;
};

/// Visits every metric of a RunSummary by name (the names of `run --json`),
/// so every writer (JSON, HDF5 attributes, results tables) lists the same set.
class MetricVisitor {
 public:
  virtual ~MetricVisitor() = default;
  virtual void Scalar(const char* name, double value) = 0;
  virtual void Integer(const char* name, long value) = 0;
  virtual void Boolean(const char* name, bool value) = 0;
  virtual void Text(const char* name, const std::string& value) = 0;
  /// One value per agent (or, for final_position, dim values per agent, agent-major).
  virtual void PerAgent(const char* name, const std::vector<double>& value) = 0;
};
void VisitMetrics(const RunSummary& s, MetricVisitor* v);

/// Receives a run's frames. Implementations decide what to keep.
class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void Begin(const TraceInfo& info) = 0;
  /// Returns false to report a failure (the run then stops with sink_error).
  virtual bool Record(const TraceFrame& frame) = 0;
  virtual void End(const RunSummary& summary) = 0;
};

/// Keeps every frame in memory (tests, small runs).
class MemorySink final : public TraceSink {
 public:
  void Begin(const TraceInfo& info) override;
  bool Record(const TraceFrame& frame) override;
  void End(const RunSummary& summary) override { summary_ = summary; }
  TraceInfo info;
  std::vector<double> t, p, v, v_star, v_c, d, z, min_distance;
  std::vector<std::int8_t> status;
  std::vector<std::int32_t> active;
  RunSummary summary_;
};

/// How a run is executed. Not part of the scenario: results are bitwise the
/// same for every value.
struct ExecutionOptions {
  int threads = 1;  ///< Threads for the phases of each step, 1..kMaxThreads.
};

/// Runs one simulation. `cancel` (may be null) stops it early when set.
/// Requires a valid config and agents whose models match world.dim.
RunSummary Simulate(const SimWorld& world, const SafetyFilter& filter,
                    const SimulationConfig& config, TraceSink* sink,
                    const std::atomic<bool>* cancel = nullptr,
                    const ExecutionOptions& exec = ExecutionOptions());

}  // namespace safeqp

#endif  // SAFEQP_CORE_SIMULATOR_H_
