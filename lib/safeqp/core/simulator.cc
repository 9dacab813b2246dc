#include "safeqp/core/simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace safeqp {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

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
  return out;
}

long SimulationConfig::Steps() const { return std::lround(duration / dt); }
int SimulationConfig::ControlStride() const {
  return static_cast<int>(std::max(1L, std::lround(dt_control / dt)));
}

void VisitMetrics(const RunSummary& s, MetricVisitor* v) {
  v->Text("status", s.status);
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
  v->Integer("qp_status_ok", s.status_counts[0]);
  v->Integer("qp_status_infeasible", s.status_counts[1]);
  v->Integer("qp_status_braking", s.status_counts[2]);
  v->Integer("qp_status_singular", s.status_counts[3]);
  v->Integer("qp_status_solver_failure", s.status_counts[4]);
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

RunSummary Simulate(const SimWorld& world, const SafetyFilter& filter,
                    const SimulationConfig& config, TraceSink* sink,
                    const std::atomic<bool>* cancel) {
  const int n = world.dim;
  const int na = static_cast<int>(world.agents.size());
  const int no = world.num_obstacles();
  const int m = na - 1 + no;  // neighbours per agent
  const long N = config.Steps();
  const int stride = config.ControlStride();
  const double dt = config.dt;
  const double dtc = stride * dt;

  RunSummary sum;
  sum.run_name = filter.params().name;
  sum.dt = dt;
  sum.dt_control = dtc;
  sum.agent_max_vstar_rate.assign(na, 0.0);
  sum.vstar_rate_peak_time.assign(na, kNaN);
  sum.vstar_total_variation.assign(na, 0.0);
  sum.braking_time.assign(na, kNaN);
  sum.stall_time.assign(na, 0.0);
  sum.time_to_goal.assign(na, kNaN);
  sum.first_collision_time = kNaN;
  sum.min_distance = std::numeric_limits<double>::infinity();

  // State and per-step buffers, allocated once.
  std::vector<int> zoff(na + 1, 0);
  for (int i = 0; i < na; ++i) zoff[i + 1] = zoff[i] + world.agents[i].model->state_dim();
  std::vector<double> p(na * n), z(zoff[na]), v(na * n), v_star(na * n, 0.0), v_c(na * n, 0.0);
  std::vector<double> prev_v_star(na * n, 0.0), d(na, 0.0), neighbors(std::max(m, 1) * n);
  std::vector<std::int8_t> status(na, 0);
  std::vector<std::int32_t> active(na * kMaxQpVars, -1);
  std::vector<FilterState> fstate(na);
  std::vector<std::unique_ptr<ActuationStepper>> steppers(na);
  for (int i = 0; i < na; ++i) {
    const SimAgent& a = world.agents[i];
    for (int k = 0; k < n; ++k) p[i * n + k] = a.p0[k];
    for (int k = 0; k < a.model->state_dim(); ++k) z[zoff[i] + k] = a.z0[k];
    steppers[i] = a.model->Discretize(dt);
  }
  FilterWorkspace ws(m, static_cast<int>(filter.basis().rows.rows()));
  FilterResult res;

  TraceInfo info;
  info.run_name = sum.run_name;
  info.dim = n;
  info.num_agents = na;
  for (const SimAgent& a : world.agents) {
    info.agent_names.push_back(a.name);
    info.state_dims.push_back(a.model->state_dim());
  }
  info.total_state = zoff[na];
  info.dt = dt;
  info.dt_control = dtc;
  info.record_every = config.record_every;
  info.expected_frames = N / config.record_every + 1 + (N % config.record_every != 0 ? 1 : 0);
  if (sink) sink->Begin(info);

  long updates = 0;
  double deviation_sum = 0.0;
  long iterations_sum = 0;
  auto pair_name = [&](int i, int j) {
    return world.agents[i].name + "-" +
           (j < na ? world.agents[j].name : "obstacle " + world.obstacle_names[j - na]);
  };

  for (long k = 0; k <= N; ++k) {
    const double t = k * dt;
    if (k % stride == 0 && k < N) {
      for (int i = 0; i < na; ++i) world.agents[i].command.Evaluate(t, &p[i * n], &v_c[i * n]);
      for (int i = 0; i < na; ++i) {
        // Neighbours from the snapshot: other agents, then obstacles.
        int r = 0;
        for (int j = 0; j < na; ++j) {
          if (j == i) continue;
          for (int a = 0; a < n; ++a) neighbors[r * n + a] = p[j * n + a];
          ++r;
        }
        for (int j = 0; j < no; ++j, ++r) {
          for (int a = 0; a < n; ++a) neighbors[r * n + a] = world.obstacles[j * n + a];
        }
        filter.Evaluate(&p[i * n], neighbors.data(), m, &v_c[i * n], &fstate[i], &ws, &res);
        status[i] = static_cast<std::int8_t>(res.status);
        d[i] = res.d;
        for (int a = 0; a < n; ++a) v_star[i * n + a] = res.v_star[a];
        for (int q = 0; q < kMaxQpVars; ++q) {
          active[i * kMaxQpVars + q] = q < res.active.size ? res.active.index[q] : -1;
        }
        ++sum.qp_evaluations;
        iterations_sum += res.iterations;
        sum.qp_max_iterations = std::max(sum.qp_max_iterations, res.iterations);
        ++sum.status_counts[static_cast<int>(res.status)];
        if (res.status == FilterStatus::kBraking && std::isnan(sum.braking_time[i])) {
          sum.braking_time[i] = t;
        }
        double dv2 = 0.0, dev2 = 0.0, vs2 = 0.0, vc2 = 0.0;
        for (int a = 0; a < n; ++a) {
          const double dv = v_star[i * n + a] - prev_v_star[i * n + a];
          dv2 += dv * dv;
          const double dev = v_star[i * n + a] - v_c[i * n + a];
          dev2 += dev * dev;
          vs2 += v_star[i * n + a] * v_star[i * n + a];
          vc2 += v_c[i * n + a] * v_c[i * n + a];
        }
        if (updates > 0) {
          const double jump = std::sqrt(dv2);
          sum.vstar_total_variation[i] += jump;
          if (jump / dtc > sum.agent_max_vstar_rate[i]) {
            sum.agent_max_vstar_rate[i] = jump / dtc;
            sum.vstar_rate_peak_time[i] = t;
          }
        }
        deviation_sum += std::sqrt(dev2);
        if (vc2 > 0.0 && std::sqrt(vs2) < 0.05 * std::sqrt(vc2)) sum.stall_time[i] += dtc;
      }
      std::copy(v_star.begin(), v_star.end(), prev_v_star.begin());
      ++updates;
    }
    // Outputs and metrics at t_k.
    double step_min = std::numeric_limits<double>::infinity();
    int pi = -1, pj = -1;
    for (int i = 0; i < na; ++i) {
      world.agents[i].model->Output(z.data() + zoff[i], &v_star[i * n], &v[i * n]);
      double e2 = 0.0;
      for (int a = 0; a < n; ++a) {
        const double e = v[i * n + a] - v_star[i * n + a];
        e2 += e * e;
      }
      sum.max_tracking_error = std::max(sum.max_tracking_error, std::sqrt(e2));
      for (int j = i + 1; j < na + no; ++j) {
        const double* q = j < na ? &p[j * n] : &world.obstacles[(j - na) * n];
        double d2 = 0.0;
        for (int a = 0; a < n; ++a) d2 += (p[i * n + a] - q[a]) * (p[i * n + a] - q[a]);
        if (d2 < step_min * step_min) {
          step_min = std::sqrt(d2);
          pi = i;
          pj = j;
        }
      }
      if (world.agents[i].command.HasGoal() && std::isnan(sum.time_to_goal[i]) &&
          world.agents[i].command.AtGoal(&p[i * n])) {
        sum.time_to_goal[i] = t;
      }
    }
    if (pi >= 0 && step_min < sum.min_distance) {
      sum.min_distance = step_min;
      sum.min_distance_time = t;
      sum.min_distance_pair = pair_name(pi, pj);
    }
    if (pi >= 0 && step_min < world.D && !sum.collision) {
      sum.collision = true;
      sum.first_collision_time = t;
      sum.collision_pair = pair_name(pi, pj);
    }
    sum.end_time = t;
    sum.steps = k;
    if (sink && (k % config.record_every == 0 || k == N)) {
      TraceFrame f;
      f.t = t;
      f.p = p.data();
      f.v = v.data();
      f.v_star = v_star.data();
      f.v_c = v_c.data();
      f.d = d.data();
      f.status = status.data();
      f.active = active.data();
      f.z = z.data();
      f.min_distance = pi >= 0 ? step_min : kNaN;
      if (!sink->Record(f)) {
        sum.status = "sink_error";
        sum.message = "the trace could not be written at t = " + std::to_string(t) + " s";
        break;
      }
    }
    if (k == N) break;
    if (cancel && cancel->load(std::memory_order_relaxed)) {
      sum.status = "interrupted";
      sum.message = "interrupted at t = " + std::to_string(t) + " s";
      break;
    }
    bool finite = true;
    int bad = -1;
    for (int i = 0; i < na; ++i) {
      steppers[i]->Step(&p[i * n], z.data() + zoff[i], &v_star[i * n]);
      double s = 0.0;
      for (int a = 0; a < n; ++a) s += p[i * n + a] * 0.0;
      for (int q = zoff[i]; q < zoff[i + 1]; ++q) s += z[q] * 0.0;
      if (s != 0.0 && bad < 0) {
        finite = false;
        bad = i;
      }
    }
    if (!finite) {
      sum.status = "non_finite";
      sum.message = "state of agent " + world.agents[bad].name + " became non-finite at t = " +
                    std::to_string((k + 1) * dt) + " s";
      sum.steps = k + 1;
      break;
    }
  }
  sum.final_position = p;
  sum.qp_mean_iterations =
      sum.qp_evaluations > 0 ? static_cast<double>(iterations_sum) / sum.qp_evaluations : 0.0;
  sum.mean_command_deviation = updates > 0 && na > 0 ? deviation_sum / (updates * na) : 0.0;
  for (double r : sum.agent_max_vstar_rate) sum.max_vstar_rate = std::max(sum.max_vstar_rate, r);
  if (!std::isfinite(sum.min_distance)) sum.min_distance = kNaN;
  if (sink) sink->End(sum);
  return sum;
}

}  // namespace safeqp
