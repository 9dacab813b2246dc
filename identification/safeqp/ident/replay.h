// Replay of a logged multi-agent flight against the simulation (`safeqp replay`,
// schema in scenarios/README.md, "Replay configs"). The log has one row per agent
// per sample (interleaved records, as in the paper's Sec. VI-C experiment) with
// the measured position p, the reference p^r, the onboard command v^c and the
// onboard safe reference v*, and optionally per-row filter parameters (D_s, the
// alpha_V gain). Rows are grouped into phases by a phase column; a phase is cut
// into segments where the time step exceeds `max_gap`.
//
// For every phase (filter RP or RPRF, parameters from the log's columns where
// present) and every actuation model, on every segment, with h_k = t_{k+1} - t_k:
//
//   closed loop   p_i(t_s) = measured; z_i = 0 (rest) or the steady state for
//                 the logged v*_i(t_s); for each sample k:
//                   rate_ik  = dp^r_i/dt from the logged p^r (backward difference
//                              (p^r_k - p^r_{k-1}) / h_{k-1}, 0 at a segment's first
//                              sample; or forward / central, `reference_rate`)
//                   v^c_i    = -k sat_L(p_i - p^r_ik) + rate_ik     (Sec. VI-C; sat_L
//                              clamps each component of the tracking error to [-L, L],
//                              no clamp when L = 0: the onboard controller of the
//                              paper's flight clamps at L = 0.4 m)
//                   v*_i     = filter(p_i, {p_j, j != i}, v^c_i)     (every agent from
//                              the same snapshot; filter state per agent, per segment)
//                   (p_i, z_i) advanced over h_k with v*_i held (ZOH; exact for
//                              linear models: ActuationModel::Discretize(h_k))
//   open loop     the same integration driven by the logged v*_ik (the model's
//                 prediction alone); fit % of the step-mean velocity
//                 (p_{k+1} - p_k) / h_k, 100 (1 - |y - yhat| / |y - mean y|) per
//                 axis over every agent and segment of the phase (as `identify`
//                 reports it, here from the closed loop's initial state).
//   filter check  v*_ik recomputed from the logged positions and the logged v^c_ik
//                 (filter state carried along each segment) against the logged
//                 v*_ik; optionally over a grid of (D_s, alpha_V) to find the
//                 parameters that bring them closest (the closed loop is then
//                 flown a second time with those).
//   command check v^c_ik recomputed from the logged p, p^r against the logged v^c.
//
// Distances are measured at the samples. The "sudden change" of v* is, per
// segment and agent, the sample with the largest |v*_k - v*_{k-1}| / h_{k-1}
// (vstar_jump arrays: segments x agents, segment-major).
// Not thread-safe per call (no shared state between calls).
#ifndef SAFEQP_IDENT_REPLAY_H_
#define SAFEQP_IDENT_REPLAY_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "safeqp/core/actuation.h"
#include "safeqp/core/safety_filter.h"
#include "safeqp/ident/log_table.h"
#include "safeqp/io/scenario_loader.h"

namespace safeqp::ident {

/// Where a config value came from (for located errors after reading).
struct ConfigPlace {
  int line = 0, column = 0;
  std::string path;
};

/// One phase to replay.
struct ReplayPhaseSpec {
  std::string name;
  double value = 0;                     ///< Value of the phase column.
  FilterType filter = FilterType::kRp;  ///< rp or rprf.
  int n_p = 11;                         ///< RPRF polygon rows (odd >= 5).
  double c_K = 1.0, c_P = 1.0;          ///< RPRF; > 0.
  ConfigPlace place;
};

/// One actuation model to fly: the paper's (SPEC section 4), an ideal one
/// (v = v*) or a linear model file (`identify` writes them).
struct ReplayModelSpec {
  enum class Kind { kPaper, kIdeal, kFile };
  std::string name;
  Kind kind = Kind::kFile;
  std::string file;  ///< kind file: resolved path.
  ConfigPlace place;
};

/// The replay config as value types (defaults: the paper's Sec. VI-C).
struct ReplayConfig {
  std::string config_file;
  // log
  std::string log_file;
  Delimiter delimiter = Delimiter::kAuto;
  std::string time = "tNow", agent = "No", phase = "state";
  std::vector<std::string> position, reference, command, safe_velocity;  ///< dim names each.
  std::string D_s_column, alpha_column;  ///< "" when the log has none.
  ConfigPlace log_place;
  int agents = 3;  ///< Agents the log must hold in every sample of every phase.
  ConfigPlace agents_place;
  // controller
  double gain = 1.7;  ///< k, 1/s.
  enum class Rate { kBackward, kForward, kCentral };
  Rate reference_rate = Rate::kBackward;
  double error_limit = 0.0;  ///< L, m; 0 = no clamp.
  // safety (used where the log has no column)
  double D = 0.2, D_s = 0.3, delta = 100.0, alpha_V = 0.3;
  enum class Initial { kRest, kSteady };
  Initial initial_state = Initial::kRest;
  double max_gap = 0.5;           ///< s: a longer step starts a new segment.
  double agree_tolerance = 1e-3;  ///< m/s: |v*_rec - v*_log| below it counts as agreeing.
  std::vector<ReplayPhaseSpec> phases;
  std::vector<ReplayModelSpec> models;
  std::vector<double> search_D_s, search_alpha_V;  ///< Filter-check grid; empty: none.
  int dim() const { return static_cast<int>(position.size()); }
};

/// "paper", "ideal", "file" (a model's `type` in replay configs).
const EnumNames<ReplayModelSpec::Kind>& ReplayModelKindNames();
const char* ToString(ReplayModelSpec::Kind k);
/// "backward", "forward", "central" (as replay configs spell them).
const EnumNames<ReplayConfig::Rate>& RateNames();
/// "rest", "steady".
const EnumNames<ReplayConfig::Initial>& InitialNames();
const char* ToString(ReplayConfig::Rate r);
const char* ToString(ReplayConfig::Initial i);

/// Reads a replay config; paths are relative to the config's directory.
bool ReadReplayConfig(const std::string& path, ReplayConfig* out, std::vector<LoadMessage>* errors);

/// Adds a model "NAME=FILE" (command line; FILE relative to the working
/// directory) or "NAME=paper" / "NAME=ideal". False with `why` when malformed.
bool AddReplayModel(const std::string& spec, ReplayConfig* config, std::string* why);

/// One phase of the log, samples in time order. Per-sample arrays are
/// sample-major, then agent, then axis (T x agents x dim).
struct PhaseLog {
  ReplayPhaseSpec spec;
  int dim = 2, agents = 0;
  std::vector<double> agent_ids;  ///< Log value of the agent column per agent index.
  std::vector<double> t;
  std::vector<int> line;           ///< Source line of each sample's first row.
  std::vector<int> segment_start;  ///< First sample of each segment, then T.
  std::vector<double> p, p_ref, v_c, v_star;
  double D_s = 0, alpha_V = 0;  ///< From the log's columns (first sample) or the config.
  bool D_s_logged = false, alpha_logged = false;
  int samples() const { return static_cast<int>(t.size()); }
  int segments() const { return static_cast<int>(segment_start.size()) - 1; }
};

/// Reads the log and splits it into the configured phases, checking columns,
/// agent counts (every sample of a phase must hold each of `agents` agents once)
/// and times. Warnings: parameter columns that vary inside a phase.
bool ReadReplayLog(const ReplayConfig& config, std::vector<PhaseLog>* out,
                   std::vector<LoadMessage>* errors, std::vector<LoadMessage>* warnings);

/// A model ready to fly.
struct ReplayModel {
  std::string name, source;
  std::shared_ptr<const ActuationModel> model;
};

/// Builds the configured models (reads model files, checks dim and stability).
bool BuildReplayModels(const ReplayConfig& config, std::vector<ReplayModel>* out,
                       std::vector<LoadMessage>* errors);

/// Sample where a per-agent figure peaks.
struct Peak {
  double value = 0, time = 0;
};

/// Closed-loop replay of one model on one phase.
struct ClosedLoop {
  std::vector<double> p, v_c, v_star, d;     ///< T x agents x dim (d: T x agents).
  std::vector<std::int8_t> status;           ///< FilterStatus, T x agents.
  std::vector<double> error;                 ///< |p_sim - p_meas|, T x agents, m.
  std::vector<double> agent_rms, agent_max;  ///< Per agent, m.
  double rms = 0, max = 0;                   ///< Over agents and samples, m.
  Peak min_distance;                         ///< Simulated, m.
  std::vector<Peak> vstar_jump;              ///< Segments x agents: max |dv*|/h, m/s^2.
  long braking_samples = 0;
};

/// Open-loop prediction with the logged v*.
struct OpenLoop {
  std::vector<double> p;          ///< T x agents x dim.
  std::vector<double> fit;        ///< Per axis, %, all agents.
  std::vector<double> agent_fit;  ///< agents x dim, %.
  double position_rms = 0;        ///< |p_pred - p_meas| RMS, m.
};

struct ModelReplay {
  std::string name, source;
  ClosedLoop closed;  ///< Filter parameters of the log (or the config).
  /// With a search grid: the closed loop again with the search's best
  /// (D_s, alpha_V), the parameters under which safeqp's filter is closest to
  /// the onboard one.
  bool has_matched = false;
  ClosedLoop matched;
  OpenLoop open;
};

/// v* recomputed from the log against the logged v*.
struct FilterCheck {
  double D_s = 0, alpha_V = 0;
  std::vector<double> v_star, d;  ///< T x agents x dim, T x agents.
  std::vector<std::int8_t> status;
  double rms = 0, max = 0;  ///< |v*_rec - v*_log|, m/s.
  double max_time = 0;
  int max_agent = 0;
  double agree_fraction = 0;  ///< Fraction of agent-samples within agree_tolerance.
  double logged_rms = 0;      ///< RMS |v*_log|, m/s (scale of the figures).
  /// Filter active (|v* - v^c| > agree_tolerance): logged / recomputed / both.
  long active_logged = 0, active_recomputed = 0, active_both = 0, count = 0;
  std::vector<Peak> vstar_jump;  ///< Segments x agents, recomputed.
};

/// The grid of 2(b): rms of the filter check at each (D_s, alpha_V).
struct FilterSearch {
  std::vector<double> D_s, alpha_V;
  std::vector<double> rms;  ///< D_s.size() x alpha_V.size().
  double best_D_s = 0, best_alpha_V = 0, best_rms = 0, best_agree_fraction = 0;
};

struct PhaseReplay {
  const PhaseLog* log = nullptr;
  FilterParams filter;
  Peak min_distance_measured;
  std::vector<Peak> vstar_jump_logged;      ///< Segments x agents.
  double command_rms = 0, command_max = 0;  ///< Logged v^c vs recomputed, m/s.
  FilterCheck check;
  FilterSearch search;
  std::vector<ModelReplay> models;
};

/// Runs every part of the replay for one phase.
PhaseReplay ReplayPhase(const ReplayConfig& config, const PhaseLog& log,
                        const std::vector<ReplayModel>& models);

/// Text summary, JSON object, HDF5 file (temporary name, renamed when complete;
/// every dataset has a `units` attribute).
std::string ReplayText(const ReplayConfig& config, const std::vector<PhaseReplay>& phases);
std::string ReplayJson(const ReplayConfig& config, const std::vector<PhaseReplay>& phases);
bool WriteReplayH5(const std::string& path, const ReplayConfig& config,
                   const std::vector<PhaseReplay>& phases, std::string* error);

}  // namespace safeqp::ident

#endif  // SAFEQP_IDENT_REPLAY_H_
