#include "safeqp/core/simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <unordered_map>

#include "safeqp/core/run_metrics.h"
#include "safeqp/core/spatial_index.h"
#include "safeqp/core/thread_pool.h"

namespace safeqp {

Problems SimulationConfig::Validate() const {
  Problems out;
  if (!std::isfinite(dt) || dt <= 0) out.push_back({"dt", "must be a finite number > 0 (s)"});
  if (!std::isfinite(duration) || duration <= 0) {
    out.push_back({"duration", "must be a finite number > 0 (s)"});
  }
  if (!std::isfinite(dt_control) || dt_control <= 0) {
    out.push_back({"dt_control", "must be a finite number > 0 (s)"});
  } else if (std::isfinite(dt) && dt > 0) {
    const double ratio = dt_control / dt;
    if (std::fabs(ratio - std::round(ratio)) > 1e-9 * ratio || std::round(ratio) < 1) {
      out.push_back({"dt_control", "must be an integer multiple of dt (dt_control / dt = " +
                                       std::to_string(ratio) + ")"});
    }
  }
  if (std::isfinite(dt) && dt > 0 && std::isfinite(duration) && duration / dt > 1e9) {
    out.push_back({"duration", "more than 10^9 steps of dt; increase dt or shorten the run"});
  }
  if (record_every < 1) out.push_back({"record_every", "must be an integer >= 1"});
  if (deadlock_breaking.rule != DeadlockBreaking::Rule::kNone) {
    for (Problem p : deadlock_breaking.Validate()) {
      p.path = "deadlock_breaking." + p.path;
      out.push_back(p);
    }
  }
  return out;
}

long SimulationConfig::Steps() const { return std::lround(duration / dt); }
int SimulationConfig::ControlStride() const {
  return static_cast<int>(std::max(1L, std::lround(dt_control / dt)));
}

void VisitMetrics(const RunSummary& s, MetricVisitor* v) {
  v->Text("status", ToString(s.status));
  v->Text("message", s.message);
  v->Scalar("end_time", s.end_time);
  v->Integer("steps", s.steps);
  v->Scalar("dt", s.dt);
  v->Scalar("dt_control", s.dt_control);
  v->Scalar("min_distance", s.min_distance);
  v->Scalar("min_distance_time", s.min_distance_time);
  v->Text("min_distance_pair", s.min_distance_pair);
  v->Boolean("collision", s.collision);
  v->Scalar("first_collision_time", s.first_collision_time);
  v->Text("collision_pair", s.collision_pair);
  v->Scalar("max_vstar_rate", s.max_vstar_rate);
  v->Scalar("max_tracking_error", s.max_tracking_error);
  v->Scalar("mean_command_deviation", s.mean_command_deviation);
  v->PerAgent("agent_max_vstar_rate", s.agent_max_vstar_rate);
  v->PerAgent("vstar_rate_peak_time", s.vstar_rate_peak_time);
  v->PerAgent("final_position", s.final_position);
  v->PerAgent("vstar_total_variation", s.vstar_total_variation);
  v->PerAgent("braking_times", s.braking_time);
  v->PerAgent("stall_time", s.stall_time);
  v->PerAgent("time_to_goal", s.time_to_goal);
  v->Integer("qp_evaluations", s.qp_evaluations);
  v->Scalar("qp_mean_iterations", s.qp_mean_iterations);
  v->Integer("qp_max_iterations", s.qp_max_iterations);
  for (int k = 0; k < kNumFilterStatuses; ++k) {
    const std::string name = std::string("qp_status_") + ToString(static_cast<FilterStatus>(k));
    v->Integer(name.c_str(), s.status_counts[k]);
  }
  v->Integer("culling_fallbacks", s.culling_fallbacks);
  v->Integer("culling_full_fallbacks", s.culling_full_fallbacks);
  v->Scalar("culling_mean_rows", s.culling_mean_rows);
  v->PerAgent("deadlock_start", s.deadlock_start);
  v->PerAgent("deadlock_time", s.deadlock_time);
  v->Integer("deadlocked_agents", s.deadlocked_agents);
  v->Integer("deadlocked_at_end", s.deadlocked_at_end);
  v->Integer("braked_agents", s.braked_agents);
  v->Integer("goal_agents", s.goal_agents);
  v->Integer("reached_goal", s.reached_goal);
}

void MemorySink::Begin(const TraceInfo& i) { info = i; }

bool MemorySink::Record(const TraceFrame& f) {
  const int na = info.num_agents, n = info.dim;
  t.push_back(f.t);
  p.insert(p.end(), f.p, f.p + na * n);
  v.insert(v.end(), f.v, f.v + na * n);
  v_star.insert(v_star.end(), f.v_star, f.v_star + na * n);
  v_c.insert(v_c.end(), f.v_c, f.v_c + na * n);
  d.insert(d.end(), f.d, f.d + na);
  z.insert(z.end(), f.z, f.z + info.total_state);
  status.insert(status.end(), f.status, f.status + na);
  active.insert(active.end(), f.active, f.active + na * kMaxQpVars);
  min_distance.push_back(f.min_distance);
  return true;
}

namespace {

// Agents per chunk of the filter phase (the unit a thread takes from its own
// block or steals from another's).
constexpr int kFilterChunk = 8;

// One thread's state in the filter phase, on cache lines of its own: the
// threads write theirs on every evaluation (counters, set sizes, results),
// and neighbouring objects of a plain vector would share lines between them.
struct alignas(64) ThreadState {
  ThreadState(int rows, int basis_rows, int points, int dim)
      : ws(rows, basis_rows), scratch(points, dim, basis_rows) {}
  FilterWorkspace ws;
  CullingScratch scratch;
  FilterResult res;
  CullingStats stats;
  std::vector<int> sensed;          // neighbours within keep_right's range
  int last = -1;                    // the agent this thread evaluated last in this pass
  RunMetrics::StepPartial metrics;  // this pass's reductions (exact under any split)
  double max_disp2 = 0.0;           // largest squared displacement of its agents' steps
  int first_bad = -1;               // smallest agent whose next state is not finite
};

// One run: the state it mutates, allocated once, and the phases of a step.
class Engine {
 public:
  Engine(const SimWorld& world, const SafetyFilter& filter, const SimulationConfig& config,
         const ExecutionOptions& exec, RunSummary* summary);
  TraceInfo Info() const;
  // Step k at t (simulator.h's pseudocode): Sense, then one Pass over the
  // agents, then Commit once the step is recorded and not stopped.
  void Sense();
  // Returns the step's smallest pair distance (NaN: none).
  double Pass(double t, bool control, bool recorded, bool integrate);
  // Makes the states Pass computed for t_{k+1} current; false when one is not
  // finite (first_non_finite() names the first such agent).
  bool Commit();
  TraceFrame Frame(double t, double step_min) const;
  int first_non_finite() const { return bad_; }
  const double* p() const { return pts_.data(); }
  RunMetrics& metrics() { return metrics_; }
  void FinishCulling();

 private:
  struct PassArgs {
    double t;
    bool control, integrate;
    double bound2;   // the metrics' threshold, squared
    bool from_near;  // bound2 <= R^2: a known near set holds the nearest point
    double dtc;      // control period, s
  };
  void PassChunk(const PassArgs& args, int begin, int end, int b);

  const SimWorld& world_;
  const SafetyFilter& filter_;
  const SimulationConfig& config_;
  int n_, na_, no_;
  ThreadPool pool_;
  NeighborCuller culler_;
  KdTree tree_;
  RunMetrics metrics_;
  RunSummary* sum_;
  // pts_ = agents' positions (the state p) followed by the obstacles; next_pts_
  // and next_z_ receive the step to t_{k+1} while pts_ and z_ are the snapshot.
  std::vector<double> pts_, z_, next_pts_, next_z_, v_, v_star_, v_c_, d_;
  std::vector<int> zoff_;
  std::vector<int> memory_;                        // per agent: culler_.memory_size() neighbour ids
  std::vector<CullingCertificate> certs_;          // per agent (RPRF)
  std::vector<NearCache> near_cache_;              // per agent
  double clock_ = 0.0;                             // sum over steps of the largest displacement, m
  bool built_ = false;                             // tree_ holds a Build of this world
  double build_clock_ = 0.0;                       // clock_ at that Build
  double refit_span_ = 0.0;                        // clock advance over which tree_ is refitted
  std::vector<RunMetrics::StepPartial> partials_;  // per thread, for EndControl / EndStep
  std::vector<std::int8_t> status_;
  std::vector<std::int32_t> active_;
  std::vector<FilterState> fstate_;
  std::vector<BreakingState> breaking_;
  // Per agent (owned by owned_steppers_); agents sharing a model object share
  // its discretisation.
  std::vector<const ActuationStepper*> steppers_;
  std::vector<std::shared_ptr<const ActuationStepper>> owned_steppers_;
  std::vector<ThreadState> threads_;  // per thread
  bool keep_right_ = false;
  int bad_ = -1;
};

Engine::Engine(const SimWorld& world, const SafetyFilter& filter, const SimulationConfig& config,
               const ExecutionOptions& exec, RunSummary* summary)
    : world_(world),
      filter_(filter),
      config_(config),
      n_(world.dim),
      na_(static_cast<int>(world.agents.size())),
      no_(world.num_obstacles()),
      pool_(exec.threads),
      culler_(filter, config.culling, na_, no_),
      metrics_(world, config.ControlStride() * config.dt, summary),
      sum_(summary) {
  const int n = n_;
  const int m = na_ - 1 + no_;  // neighbours per agent
  const int n_p = static_cast<int>(filter.basis().rows.rows());
  zoff_.assign(na_ + 1, 0);
  for (int i = 0; i < na_; ++i) zoff_[i + 1] = zoff_[i] + world.agents[i].model->state_dim();
  pts_.assign(static_cast<size_t>(na_ + no_) * n, 0.0);
  z_.assign(zoff_[na_], 0.0);
  v_.assign(static_cast<size_t>(na_) * n, 0.0);
  v_star_.assign(static_cast<size_t>(na_) * n, 0.0);
  v_c_.assign(static_cast<size_t>(na_) * n, 0.0);
  d_.assign(na_, 0.0);
  status_.assign(na_, 0);
  active_.assign(static_cast<size_t>(na_) * kMaxQpVars, -1);
  fstate_.assign(na_, FilterState());
  breaking_.assign(na_, BreakingState());
  memory_.assign(static_cast<size_t>(na_) * culler_.memory_size(), -1);
  if (filter.params().type == FilterType::kRprf) certs_.resize(na_);  // prepared when first used
  near_cache_.resize(na_);
  steppers_.resize(na_);
  std::unordered_map<const ActuationModel*, const ActuationStepper*> discretised;
  const ActuationModel* last_model = nullptr;  // agents sharing a model are usually adjacent
  const ActuationStepper* last_stepper = nullptr;
  for (int i = 0; i < na_; ++i) {
    const SimAgent& a = world.agents[i];
    for (int k = 0; k < n; ++k) pts_[i * n + k] = a.p0[k];
    std::copy(a.z0.data(), a.z0.data() + (zoff_[i + 1] - zoff_[i]), z_.data() + zoff_[i]);
    if (a.model.get() != last_model) {
      const ActuationStepper*& st = discretised[a.model.get()];
      if (st == nullptr) {
        owned_steppers_.push_back(a.model->Discretize(config.dt));
        st = owned_steppers_.back().get();
      }
      last_model = a.model.get();
      last_stepper = st;
    }
    steppers_[i] = last_stepper;
  }
  std::copy(world.obstacles.begin(), world.obstacles.end(), pts_.begin() + na_ * n);
  next_pts_ = pts_;
  next_z_ = z_;
  // A quarter of the near radius, the near caches' skin: on the 1000-agent
  // random crossing (scenarios/more/crossing10000.yaml's generator at N = 1000)
  // 7 % less CPU than a Build every step over 3 s of flight; a span of 2 R
  // loses half of that to looser boxes.
  refit_span_ = 0.25 * culler_.near_radius();
  const int T = pool_.threads();
  keep_right_ = config.deadlock_breaking.rule == DeadlockBreaking::Rule::kKeepRight;
  threads_.reserve(T);
  for (int b = 0; b < T; ++b) {
    threads_.emplace_back(std::max(m, 0), n_p, na_ + no_, n);
    if (keep_right_) threads_.back().sensed.reserve(static_cast<size_t>(na_ + no_));
  }
  partials_.resize(T);
}

TraceInfo Engine::Info() const {
  TraceInfo info;
  info.run_name = filter_.params().name;
  info.dim = n_;
  info.num_agents = na_;
  for (const SimAgent& a : world_.agents) {
    info.agent_names.push_back(a.name);
    info.state_dims.push_back(a.model->state_dim());
  }
  info.total_state = zoff_[na_];
  info.dt = config_.dt;
  info.dt_control = config_.ControlStride() * config_.dt;
  info.record_every = config_.record_every;
  const long N = config_.Steps();
  info.expected_frames = N / config_.record_every + 1 + (N % config_.record_every != 0 ? 1 : 0);
  return info;
}

// (a) Sense: the k-d tree over the snapshot (agents and obstacles).
// Between Builds the tree is refitted to the moved points (same partition,
// tight boxes: exact, cheaper) until the displacement clock has advanced by
// refit_span_ since the Build; the schedule depends on the clock alone, so it
// is the same for every thread count.
void Engine::Sense() {
  if (built_ && clock_ - build_clock_ <= refit_span_) {
    tree_.Refit(pts_.data(), &pool_);
    return;
  }
  tree_.Build(pts_.data(), na_ + no_, n_, &pool_);
  built_ = true;
  build_clock_ = clock_;
}

// One pass over the agents at t_k, each agent's part of the pseudocode in its
// order: (b) the filter when `control`, the output v = g(z, v*) and the
// nearest point within the metrics' threshold, the metrics' per-agent part,
// and when `integrate` (c) the step to t_{k+1} into next_pts_ / next_z_, so
// every agent reads the same snapshot pts_ until Commit. Chunks of agents,
// each thread's own block first and the others' leftovers after: an
// evaluation's cost varies (a certification search or none), so fixed blocks
// would leave a thread idle, while a shared queue would move agents (their
// certificates and memory) between cores from step to step. Every per-agent
// result depends on the snapshot and that agent's state only, and the
// reductions (RunMetrics::StepPartial, the largest displacement, the first
// non-finite agent) are exact under any split, so which thread took which
// chunk changes no bit.
double Engine::Pass(double t, bool control, bool recorded, bool integrate) {
  const double threshold = metrics_.Threshold(recorded);
  const double bound2 = threshold * threshold;
  // The nearest point from the filter's near set of this snapshot
  // (CullingScratch::near_nearest) when that holds every point within the
  // threshold, or holds a point at all (every point within R is in it, so its
  // nearest is the nearest of all), else from a query.
  const double R = culler_.near_radius();
  const bool from_near = bound2 <= R * R;
  const double dtc = config_.ControlStride() * config_.dt;
  if (control) metrics_.BeginControl(t);
  for (ThreadState& ts : threads_) {
    ts.last = -1;
    ts.metrics.Reset();
    ts.max_disp2 = 0.0;
    ts.first_bad = -1;
  }
  const PassArgs args{t, control, integrate, bound2, from_near, dtc};
  // (One reference captured: the closure fits std::function's buffer, so the
  // pass allocates nothing.)
  pool_.ParallelForDynamic(na_, kFilterChunk, [this, &args](int begin, int end, int b) {
    PassChunk(args, begin, end, b);
  });
  const int T = static_cast<int>(threads_.size());
  for (int b = 0; b < T; ++b) partials_[b] = threads_[b].metrics;
  if (control) metrics_.EndControl(partials_.data(), T);
  return metrics_.EndStep(t, partials_.data(), T);
}

// Agents [begin, end) of the pass on thread b.
// Within a chunk the filter runs for all its agents first, then the rest
// for all of them: agent by agent (the filter's code and the rest's
// alternating) one thread took 6-7 % more CPU at N = 1000 than separate
// phases (bench scale_circle1000, two runs of 8 rounds); chunk by chunk it
// takes the same.
void Engine::PassChunk(const PassArgs& args, int begin, int end, int b) {
  const int n = n_;
  const double t = args.t, bound2 = args.bound2, dtc = args.dtc;
  const bool control = args.control, integrate = args.integrate, from_near = args.from_near;
  ThreadState& ts = threads_[b];
  FilterResult& res = ts.res;
  const CullingScratch& cs = ts.scratch;
  // Per agent of the chunk: the nearest point from its near set (when known).
  bool near_known[kFilterChunk] = {};
  int near_id[kFilterChunk];
  double near_d2[kFilterChunk];
  int iterations[kFilterChunk];  // QP iterations of its evaluation
  if (control) {
    for (int i = begin; i < end; ++i) {
      const double* p = &pts_[i * n];
      double* v_star = &v_star_[i * n];
      double* v_c = &v_c_[i * n];
      world_.agents[i].command.Evaluate(t, p, v_c);
      if (keep_right_) {
        std::vector<int>& ids = ts.sensed;
        ids.clear();
        const double range = config_.deadlock_breaking.range;
        tree_.RadiusQuery(p, range * range, i, &ids);
        ApplyKeepRightBias(config_.deadlock_breaking, n, i, pts_.data(), ids.data(),
                           static_cast<int>(ids.size()), v_c);
      }
      ApplyDeadlockBreaking(config_.deadlock_breaking, n, dtc, config_.seed, i, v_star,
                            &breaking_[i], v_c);
      // The previous agent, when this thread evaluated it in this pass (just
      // now: the same chunk, or the chunk before when this one follows it),
      // lends its maximisers as hints: neighbours by index are often
      // neighbours in space. Only this thread wrote that memory in this pass,
      // so reading it races with nothing. Hints change the cost only, never
      // the answer, so which thread took which chunk does not matter.
      const size_t msize = culler_.memory_size();
      const bool hinted = i > 0 && ts.last == i - 1;
      culler_.Evaluate(i, tree_, pts_.data(), v_c, &fstate_[i], &memory_[i * msize], &ts.ws,
                       &ts.scratch, &res, &ts.stats, certs_.empty() ? nullptr : &certs_[i], clock_,
                       hinted ? &memory_[(i - 1) * msize] : nullptr, &near_cache_[i]);
      ts.last = i;
      near_known[i - begin] = cs.near_known;
      near_id[i - begin] = cs.near_nearest;
      near_d2[i - begin] = cs.near_nearest_d2;
      status_[i] = static_cast<std::int8_t>(res.status);
      d_[i] = res.d;
      for (int a = 0; a < n; ++a) v_star[a] = res.v_star[a];
      for (int q = 0; q < kMaxQpVars; ++q) {
        active_[i * kMaxQpVars + q] = q < res.active.size ? res.active.index[q] : -1;
      }
      iterations[i - begin] = res.iterations;
    }
  }
  for (int i = begin; i < end; ++i) {
    const double* p = &pts_[i * n];
    const double* v_star = &v_star_[i * n];
    const int c = i - begin;
    if (control) {
      metrics_.ControlAgent(i, v_star, &v_c_[i * n], status_[i], iterations[c], &ts.metrics);
    }
    // Outputs and the nearest point (z_.data() + offset: z_ is empty, data()
    // may be null, when no model has a state).
    world_.agents[i].model->Output(z_.data() + zoff_[i], v_star, &v_[i * n]);
    int nearest;
    double nearest_d2 = 0.0;
    if (near_known[c] && (from_near || near_id[c] >= 0)) {
      const bool hit = near_id[c] >= 0 && near_d2[c] < bound2;
      nearest = hit ? near_id[c] : -1;
      if (hit) nearest_d2 = near_d2[c];
    } else {
      nearest = tree_.Nearest(p, i, bound2, &nearest_d2);
    }
    metrics_.StepAgent(i, t, p, &v_[i * n], v_star, nearest_d2, nearest, &ts.metrics);
    if (!integrate) continue;
    double* np = &next_pts_[i * n];
    double* nz = next_z_.data() + zoff_[i];
    for (int a = 0; a < n; ++a) np[a] = p[a];
    std::copy(z_.data() + zoff_[i], z_.data() + zoff_[i + 1], nz);
    steppers_[i]->Step(np, nz, v_star);
    double d2 = 0.0;
    double s = 0.0;  // NaN or inf in any entry makes s non-zero
    for (int a = 0; a < n; ++a) {
      d2 += (np[a] - p[a]) * (np[a] - p[a]);
      s += np[a] * 0.0;
    }
    for (int q = zoff_[i]; q < zoff_[i + 1]; ++q) s += next_z_[q] * 0.0;
    ts.max_disp2 = std::max(ts.max_disp2, d2);
    if (s != 0.0 && (ts.first_bad < 0 || i < ts.first_bad)) ts.first_bad = i;
  }
}

// (c) The states of t_{k+1} become current; the clock advances by the
// largest displacement.
bool Engine::Commit() {
  pts_.swap(next_pts_);  // both hold the obstacles, which never move
  z_.swap(next_z_);
  bad_ = -1;
  double max2 = 0.0;
  for (const ThreadState& ts : threads_) {
    if (ts.first_bad >= 0 && (bad_ < 0 || ts.first_bad < bad_)) bad_ = ts.first_bad;
    max2 = std::max(max2, ts.max_disp2);
  }
  clock_ += std::sqrt(max2);
  return bad_ < 0;
}

TraceFrame Engine::Frame(double t, double step_min) const {
  TraceFrame f;
  f.t = t;
  f.p = pts_.data();
  f.v = v_.data();
  f.v_star = v_star_.data();
  f.v_c = v_c_.data();
  f.d = d_.data();
  f.status = status_.data();
  f.active = active_.data();
  f.z = z_.data();
  f.min_distance = step_min;
  return f;
}

void Engine::FinishCulling() {
  CullingStats total;
  for (const ThreadState& ts : threads_) total.Add(ts.stats);
  sum_->culling_fallbacks = total.fallbacks;
  sum_->culling_full_fallbacks = total.full_fallbacks;
  sum_->culling_mean_rows =
      total.evaluations > 0 ? static_cast<double>(total.rows) / total.evaluations : 0.0;
}

}  // namespace

RunSummary Simulate(const SimWorld& world, const SafetyFilter& filter,
                    const SimulationConfig& config, TraceSink* sink,
                    const std::atomic<bool>* cancel, const ExecutionOptions& exec) {
  const long N = config.Steps();
  const int stride = config.ControlStride();
  const double dt = config.dt;
  RunSummary sum;
  sum.run_name = filter.params().name;
  sum.dt = dt;
  sum.dt_control = stride * dt;
  Engine engine(world, filter, config, exec, &sum);
  if (sink) sink->Begin(engine.Info());
  for (long k = 0; k <= N; ++k) {
    const double t = k * dt;
    const bool recorded = sink && (k % config.record_every == 0 || k == N);
    const bool control = k % stride == 0 && k < N;
    engine.Sense();
    const double step_min = engine.Pass(t, control, recorded, k < N);
    sum.end_time = t;
    sum.steps = k;
    if (recorded && !sink->Record(engine.Frame(t, step_min))) {
      sum.status = RunStatus::kSinkError;
      sum.message = "the trace could not be written at t = " + std::to_string(t) + " s";
      break;
    }
    if (k == N) break;
    if (cancel && cancel->load(std::memory_order_relaxed)) {
      sum.status = RunStatus::kInterrupted;
      sum.message = "interrupted at t = " + std::to_string(t) + " s";
      break;
    }
    if (!engine.Commit()) {
      sum.status = RunStatus::kNonFinite;
      sum.message = "state of agent " + world.agents[engine.first_non_finite()].name +
                    " became non-finite at t = " + std::to_string((k + 1) * dt) + " s";
      sum.steps = k + 1;
      break;
    }
  }
  engine.metrics().Finish(engine.p());
  engine.FinishCulling();
  if (sink) sink->End(sum);
  return sum;
}

}  // namespace safeqp
