// Scenario value types: what a scenario file describes, independent of YAML.
// The YAML reader (io/scenario_loader.h) fills these; Validate() runs the
// semantic checks that need the whole scenario.
#ifndef SAFEQP_CORE_SCENARIO_H_
#define SAFEQP_CORE_SCENARIO_H_

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "safeqp/core/actuation.h"
#include "safeqp/core/barrier.h"
#include "safeqp/core/command.h"
#include "safeqp/core/filter_map.h"
#include "safeqp/core/problem.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/core/simulator.h"

namespace safeqp {

/// A static circular obstacle (its disc of radius D is the unsafe set).
struct ObstacleSpec {
  std::string name;          ///< Optional label; defaults to "obstacle<k>".
  Eigen::VectorXd position;  ///< dimension entries, m.
};

/// One controlled agent.
struct AgentSpec {
  std::string name;          ///< Optional label; defaults to "agent<k>".
  Eigen::VectorXd position;  ///< Initial / evaluated position, m.
  CommandSpec command;
  ActuationSpec actuation;  ///< Default: ideal (v = v*).
  /// Initial actual velocity (the actuation starts in the steady state that
  /// outputs it); empty means at rest (z(0) = 0).
  Eigen::VectorXd initial_velocity;
};

/// A map of a filter's output over a grid of one agent's positions (2-D only).
struct MapConfig {
  bool enabled = false;
  int agent = 0;  ///< Index of the agent whose position is varied.
  GridSpec grid;
  bool has_feasible_point = false;
  std::array<double, 2> feasible_point{};  ///< Where feasible sets are drawn.
  double feasible_box = 3.0;               ///< Half-width of the v* window, m/s.
};

/// A per-frame dataset of a trace (layout in io/trace_writer.h). The time
/// stamps t are always recorded and have no entry here.
enum class TraceField { kP, kV, kVStar, kVC, kD, kStatus, kActive, kZ, kMinDistance };
constexpr int kNumTraceFields = 9;
/// The dataset names: "p", "v", "v_star", "v_c", "d", "status", "active", "z",
/// "min_distance" (the names `output.fields` accepts), in enumerator order.
const EnumNames<TraceField>& TraceFieldNames();
const char* ToString(TraceField f);

/// What a trace records (`output:` in a scenario). Default: every field of
/// every agent.
struct OutputConfig {
  /// fields[static_cast<int>(f)]: whether TraceField f is recorded.
  std::array<bool, kNumTraceFields> fields{true, true, true, true, true, true, true, true, true};
  /// Indices into Scenario::agents of the recorded agents, ascending and
  /// unique; empty records every agent.
  std::vector<int> agents;
  bool Records(TraceField f) const { return fields[static_cast<int>(f)]; }
};

/// Most agents of one scenario (10^4): each control update solves one QP per
/// agent over its neighbours, so a step costs up to N (N - 1) rows.
constexpr std::size_t kMaxAgents = 10000;
/// Approximate CPU seconds per agent-step (one agent's filter and actuation
/// over one control period) near the agent limit: 2e-5 s, i.e. 5e4
/// agent-steps per CPU-second, the rate measured at 8192 agents on a circle
/// (scale_circle8192 in bench/README.md, culling on). The basis of the time
/// estimate in the refusal of a scenario beyond kMaxAgents; the cost grows
/// with N and with the density of neighbours.
constexpr double kApproxAgentStepCpuSeconds = 2e-5;
/// Largest |coordinate| of a position (agents, obstacles, goals), m: far
/// beyond any scene, and small enough that squared distances stay exact to
/// well below D.
constexpr double kMaxCoordinate = 1e6;
/// Largest |component| of a velocity given in the scenario (command
/// velocities, initial velocities, vmax), m/s.
constexpr double kMaxSpeed = 1e3;

/// A whole scenario.
struct Scenario {
  std::string name;
  std::string description;
  std::string source_path;  ///< File it was read from ("" for strings).
  std::string text;         ///< The scenario text as read.
  int dimension = 2;        ///< 2 or 3.
  BarrierParams safety;     ///< The one owner; the loader copies it into each filter
                            ///< (FilterParams::barrier says why), Validate checks the copies.
  std::vector<ObstacleSpec> obstacles;
  std::vector<AgentSpec> agents;
  std::vector<FilterParams> filters;
  MapConfig map;
  SimulationConfig simulation;
  /// True when the scenario gives no simulation.record_every: `run` then picks
  /// the decimation with AutoRecordEvery (io/trace_writer.h) instead of
  /// simulation.record_every (1 as loaded). Set by the loader; false for
  /// scenarios built in code.
  bool record_every_auto = false;
  OutputConfig output;

  /// Semantic checks needing the whole scenario: at most kMaxAgents agents,
  /// dimensions of every vector, finite values, positions within
  /// kMaxCoordinate and velocities within kMaxSpeed, each filter's Validate, positions of
  /// agents/obstacles coinciding (closer than kSingularDistance), map agent index and grid,
  /// output.agents indices (in range, ascending, unique).
  /// Paths are absolute field paths such as "agents[1].position" or
  /// "filters[0].basis.n_p".
  Problems Validate() const;

  /// Positions of every agent except `agent` followed by every obstacle, as
  /// an m x dimension row-major array (the neighbours of `agent`).
  std::vector<double> NeighborsOf(int agent) const;

  /// The simulated world: every agent's actuation model built with its own
  /// seed MixSeed(simulation.seed + agent index), initial states, obstacles.
  /// Requires a scenario that passed Validate().
  SimWorld BuildWorld() const;
};

}  // namespace safeqp

#endif  // SAFEQP_CORE_SCENARIO_H_
