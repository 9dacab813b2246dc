#include "safeqp/core/run_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace safeqp {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

RunMetrics::RunMetrics(const SimWorld& world, double dt_control, RunSummary* summary)
    : world_(world),
      dtc_(dt_control),
      sum_(summary),
      na_(static_cast<int>(world.agents.size())),
      n_(world.dim) {
  RunSummary& s = *sum_;
  s.agent_max_vstar_rate.assign(na_, 0.0);
  s.vstar_rate_peak_time.assign(na_, kNaN);
  s.vstar_total_variation.assign(na_, 0.0);
  s.braking_time.assign(na_, kNaN);
  s.stall_time.assign(na_, 0.0);
  s.time_to_goal.assign(na_, kNaN);
  s.first_collision_time = kNaN;
  s.min_distance = kInf;
  s.deadlock_start.assign(na_, kNaN);
  s.deadlock_time.assign(na_, 0.0);
  prev_v_star_.assign(static_cast<size_t>(na_) * n_, 0.0);
  deadlock_updates_ = std::max(1L, static_cast<long>(std::ceil(kDeadlockTime / dtc_ - 1e-9)));
  stuck_.assign(na_, 0);
  stuck_run_.assign(na_, 0);
  stuck_since_.assign(na_, kNaN);
  deviation_.assign(na_, 0.0);
}

double RunMetrics::Threshold(bool recorded) const {
  if (recorded) return kInf;
  return sum_->collision ? sum_->min_distance : std::max(sum_->min_distance, world_.D);
}

void RunMetrics::StepPartial::Reset() {
  best2 = kInf;
  pi = pj = -1;
  max_tracking_error = 0.0;
  evaluations = iterations_sum = 0;
  max_iterations = 0;
  for (long& c : status_counts) c = 0;
}

void RunMetrics::OnControl(double t, const double* v_star, const double* v_c,
                           const std::int8_t* status, const int* iterations) {
  StepPartial part;
  BeginControl(t);
  const int n = n_;
  for (int i = 0; i < na_; ++i) {
    ControlAgent(i, &v_star[i * n], &v_c[i * n], status[i], iterations[i], &part);
  }
  EndControl(&part, 1);
}

double RunMetrics::OnStep(double t, const double* p, const double* v, const double* v_star,
                          const double* nearest_d2, const int* nearest) {
  StepPartial part;
  const int n = n_;
  for (int i = 0; i < na_; ++i) {
    StepAgent(i, t, &p[i * n], &v[i * n], &v_star[i * n], nearest_d2[i], nearest[i], &part);
  }
  return EndStep(t, &part, 1);
}

void RunMetrics::BeginControl(double t) {
  control_pending_ = true;
  control_t_ = t;
}

void RunMetrics::ControlAgent(int i, const double* v_star, const double* v_c, std::int8_t status,
                              int iterations, StepPartial* part) {
  RunSummary& s = *sum_;
  const int n = n_;
  ++part->evaluations;
  part->iterations_sum += iterations;
  part->max_iterations = std::max(part->max_iterations, iterations);
  ++part->status_counts[status];
  if (status == static_cast<std::int8_t>(FilterStatus::kBraking) && std::isnan(s.braking_time[i])) {
    s.braking_time[i] = control_t_;
  }
  double dv2 = 0.0, dev2 = 0.0, vs2 = 0.0, vc2 = 0.0;
  double* prev = &prev_v_star_[static_cast<size_t>(i) * n];
  for (int a = 0; a < n; ++a) {
    const double vs = v_star[a];
    const double dv = vs - prev[a];
    dv2 += dv * dv;
    const double dev = vs - v_c[a];
    dev2 += dev * dev;
    vs2 += vs * vs;
    vc2 += v_c[a] * v_c[a];
    prev[a] = vs;
  }
  if (updates_ > 0) {
    const double jump = std::sqrt(dv2);
    s.vstar_total_variation[i] += jump;
    if (jump / dtc_ > s.agent_max_vstar_rate[i]) {
      s.agent_max_vstar_rate[i] = jump / dtc_;
      s.vstar_rate_peak_time[i] = control_t_;
    }
  }
  deviation_[i] = std::sqrt(dev2);
  if (vc2 > 0.0 && std::sqrt(vs2) < 0.05 * std::sqrt(vc2)) s.stall_time[i] += dtc_;
  stuck_[i] = vc2 > 0.0 && std::sqrt(vs2) < kDeadlockFraction * std::sqrt(vc2) &&
              status != static_cast<std::int8_t>(FilterStatus::kBraking);
}

void RunMetrics::EndControl(const StepPartial* parts, int count) {
  RunSummary& s = *sum_;
  for (int b = 0; b < count; ++b) {
    const StepPartial& q = parts[b];
    s.qp_evaluations += q.evaluations;
    iterations_sum_ += q.iterations_sum;
    s.qp_max_iterations = std::max(s.qp_max_iterations, q.max_iterations);
    for (int k = 0; k < kNumFilterStatuses; ++k) s.status_counts[k] += q.status_counts[k];
  }
  for (int i = 0; i < na_; ++i) deviation_sum_ += deviation_[i];  // agent order
  ++updates_;
}

void RunMetrics::StepAgent(int i, double t, const double* p, const double* v, const double* v_star,
                           double nearest_d2, int j, StepPartial* part) {
  RunSummary& s = *sum_;
  const int n = n_;
  double e2 = 0.0;
  for (int a = 0; a < n; ++a) {
    const double e = v[a] - v_star[a];
    e2 += e * e;
  }
  part->max_tracking_error = std::max(part->max_tracking_error, std::sqrt(e2));
  if (j >= 0) {
    const int a = std::min(i, j), b = std::max(i, j);
    if (nearest_d2 < part->best2 ||
        (nearest_d2 == part->best2 && (a < part->pi || (a == part->pi && b < part->pj)))) {
      part->best2 = nearest_d2;
      part->pi = a;
      part->pj = b;
    }
  }
  const CommandSpec& c = world_.agents[i].command;
  const bool at_goal = c.HasGoal() && c.AtGoal(p);
  if (at_goal && std::isnan(s.time_to_goal[i])) s.time_to_goal[i] = t;
  if (control_pending_) {
    if (stuck_[i] && !at_goal) {
      if (stuck_run_[i] == 0) stuck_since_[i] = control_t_;
      ++stuck_run_[i];
      if (stuck_run_[i] == deadlock_updates_) {
        if (std::isnan(s.deadlock_start[i])) s.deadlock_start[i] = stuck_since_[i];
        s.deadlock_time[i] += deadlock_updates_ * dtc_;
      } else if (stuck_run_[i] > deadlock_updates_) {
        s.deadlock_time[i] += dtc_;
      }
    } else {
      stuck_run_[i] = 0;
    }
  }
}

double RunMetrics::EndStep(double t, const StepPartial* parts, int count) {
  RunSummary& s = *sum_;
  double best2 = kInf;
  int pi = -1, pj = -1;
  for (int b = 0; b < count; ++b) {
    const StepPartial& q = parts[b];
    s.max_tracking_error = std::max(s.max_tracking_error, q.max_tracking_error);
    if (q.pi >= 0 &&
        (q.best2 < best2 || (q.best2 == best2 && (q.pi < pi || (q.pi == pi && q.pj < pj))))) {
      best2 = q.best2;
      pi = q.pi;
      pj = q.pj;
    }
  }
  control_pending_ = false;
  if (pi < 0) return kNaN;
  const double step_min = std::sqrt(best2);
  if (step_min < s.min_distance) {
    s.min_distance = step_min;
    s.min_distance_time = t;
    s.min_distance_pair = PairName(pi, pj);
  }
  if (step_min < world_.D && !s.collision) {
    s.collision = true;
    s.first_collision_time = t;
    s.collision_pair = PairName(pi, pj);
  }
  return step_min;
}

void RunMetrics::Finish(const double* p) {
  RunSummary& s = *sum_;
  s.final_position.assign(p, p + static_cast<size_t>(na_) * n_);
  s.qp_mean_iterations =
      s.qp_evaluations > 0 ? static_cast<double>(iterations_sum_) / s.qp_evaluations : 0.0;
  s.mean_command_deviation = updates_ > 0 && na_ > 0 ? deviation_sum_ / (updates_ * na_) : 0.0;
  for (double r : s.agent_max_vstar_rate) s.max_vstar_rate = std::max(s.max_vstar_rate, r);
  for (int i = 0; i < na_; ++i) {
    s.deadlocked_agents += !std::isnan(s.deadlock_start[i]);
    s.deadlocked_at_end += stuck_run_[i] >= deadlock_updates_;
    s.braked_agents += !std::isnan(s.braking_time[i]);
    s.goal_agents += world_.agents[i].command.HasGoal();
    s.reached_goal += !std::isnan(s.time_to_goal[i]);
  }
  if (!std::isfinite(s.min_distance)) s.min_distance = kNaN;
}

std::string RunMetrics::PairName(int i, int j) const {
  return world_.agents[i].name + "-" +
         (j < na_ ? world_.agents[j].name : "obstacle " + world_.obstacle_names[j - na_]);
}

}  // namespace safeqp
