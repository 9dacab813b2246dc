#include "safeqp/ident/replay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>

#include "safeqp/core/problem.h"
#include "safeqp/ident/json.h"
#include "safeqp/ident/model_file.h"
#include "safeqp/io/h5_writer.h"
#include "safeqp/io/units.h"

namespace safeqp::ident {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

LoadMessage At(const std::string& file, const ConfigPlace& p, const std::string& message,
               bool warning = false) {
  LoadMessage m;
  m.file = file;
  m.line = p.line;
  m.column = p.column;
  m.path = p.path;
  m.message = message;
  m.warning = warning;
  return m;
}

std::string Num(double v) { return FormatNumber(v, 6); }

std::string PhaseLabel(const ReplayConfig& c, const ReplayPhaseSpec& p) {
  return "phase '" + p.name + "' (" + c.phase + " == " + Num(p.value) + ")";
}

/// Filter evaluations of every agent from one snapshot of positions (agents x dim).
class FilterRunner {
 public:
  FilterRunner(const FilterParams& params, int dim, int agents)
      : filter_(SafetyFilter::Create(params, dim)),
        ws_(agents, std::max(params.n_p, 1)),
        dim_(dim),
        agents_(agents),
        neighbors_(static_cast<size_t>(agents) * dim),
        states_(agents) {}
  bool ok() const { return filter_ != nullptr; }
  void Reset() {
    for (FilterState& s : states_) s.Reset();
  }
  /// v* (agents x dim), d and status (agents) for positions p and commands v_c.
  void Run(const double* p, const double* v_c, double* v_star, double* d, std::int8_t* status) {
    for (int i = 0; i < agents_; ++i) {
      int m = 0;
      for (int j = 0; j < agents_; ++j) {
        if (j == i) continue;
        for (int a = 0; a < dim_; ++a)
          neighbors_[static_cast<size_t>(m) * dim_ + a] = p[j * dim_ + a];
        ++m;
      }
      filter_->Evaluate(p + i * dim_, neighbors_.data(), m, v_c + i * dim_, &states_[i], &ws_,
                        &result_);
      for (int a = 0; a < dim_; ++a) v_star[i * dim_ + a] = result_.v_star[a];
      d[i] = result_.d;
      status[i] = static_cast<std::int8_t>(result_.status);
    }
  }

 private:
  std::unique_ptr<SafetyFilter> filter_;
  FilterWorkspace ws_;
  int dim_, agents_;
  std::vector<double> neighbors_;
  std::vector<FilterState> states_;
  FilterResult result_;
};

/// Discretisations of one model, one per distinct step length.
class StepperCache {
 public:
  explicit StepperCache(const ActuationModel& model) : model_(model) {}
  const ActuationStepper& For(double h) {
    auto it = cache_.find(h);
    if (it == cache_.end()) it = cache_.emplace(h, model_.Discretize(h)).first;
    return *it->second;
  }

 private:
  const ActuationModel& model_;
  std::map<double, std::unique_ptr<ActuationStepper>> cache_;
};

double Norm(const double* x, int n) {
  double s = 0;
  for (int a = 0; a < n; ++a) s += x[a] * x[a];
  return std::sqrt(s);
}

double Dist(const double* x, const double* y, int n) {
  double s = 0;
  for (int a = 0; a < n; ++a) s += (x[a] - y[a]) * (x[a] - y[a]);
  return std::sqrt(s);
}

/// Smallest pair distance over samples (p: T x agents x dim).
Peak MinDistance(const PhaseLog& log, const std::vector<double>& p) {
  Peak out{std::numeric_limits<double>::infinity(), 0};
  const int n = log.dim, N = log.agents;
  for (int k = 0; k < log.samples(); ++k) {
    const double* pk = p.data() + static_cast<size_t>(k) * N * n;
    for (int i = 0; i < N; ++i) {
      for (int j = i + 1; j < N; ++j) {
        const double dd = Dist(pk + i * n, pk + j * n, n);
        if (dd < out.value) out = {dd, log.t[k]};
      }
    }
  }
  return out;
}

/// Per segment and agent (segment-major): max over the segment's samples of
/// |v*_k - v*_{k-1}| / h_{k-1}.
std::vector<Peak> VstarJumps(const PhaseLog& log, const std::vector<double>& v) {
  const int n = log.dim, N = log.agents;
  std::vector<Peak> out(static_cast<size_t>(log.segments()) * N);
  for (int s = 0; s < log.segments(); ++s) {
    for (int i = 0; i < N; ++i)
      out[static_cast<size_t>(s) * N + i].time = log.t[log.segment_start[s]];
    for (int k = log.segment_start[s] + 1; k < log.segment_start[s + 1]; ++k) {
      const double h = log.t[k] - log.t[k - 1];
      for (int i = 0; i < N; ++i) {
        const double* a = v.data() + (static_cast<size_t>(k) * N + i) * n;
        const double* b = v.data() + (static_cast<size_t>(k - 1) * N + i) * n;
        const double rate = Dist(a, b, n) / h;
        Peak& p = out[static_cast<size_t>(s) * N + i];
        if (rate > p.value) p = {rate, log.t[k]};
      }
    }
  }
  return out;
}

FilterParams MakeFilterParams(const ReplayConfig& c, const PhaseLog& log, double D_s,
                              double alpha) {
  FilterParams fp;
  fp.name = log.spec.name;
  fp.type = log.spec.filter;
  fp.barrier.D = c.D;
  fp.barrier.D_s = D_s;
  fp.barrier.alpha_c = alpha;
  fp.delta = c.delta;
  fp.n_p = log.spec.n_p;
  fp.c_K = log.spec.c_K;
  fp.c_P = log.spec.c_P;
  return fp;
}

/// dp^r/dt from the logged references (T x agents x dim), per `reference_rate`.
std::vector<double> ReferenceRates(const ReplayConfig& c, const PhaseLog& log) {
  const int n = log.dim, N = log.agents;
  std::vector<double> rate(log.p_ref.size(), 0.0);
  auto pr = [&](int k, int i, int a) {
    return log.p_ref[(static_cast<size_t>(k) * N + i) * n + a];
  };
  for (int s = 0; s < log.segments(); ++s) {
    const int s0 = log.segment_start[s], s1 = log.segment_start[s + 1];
    for (int k = s0; k < s1; ++k) {
      int lo = k, hi = k;
      switch (c.reference_rate) {
        case ReplayConfig::Rate::kBackward:
          lo = k - 1;
          break;
        case ReplayConfig::Rate::kForward:
          hi = k + 1;
          break;
        case ReplayConfig::Rate::kCentral:
          lo = std::max(k - 1, s0);
          hi = std::min(k + 1, s1 - 1);
          break;
      }
      if (lo < s0 || hi >= s1 || lo == hi) continue;  // no neighbour sample: 0
      const double h = log.t[hi] - log.t[lo];
      for (int i = 0; i < N; ++i) {
        for (int a = 0; a < n; ++a)
          rate[(static_cast<size_t>(k) * N + i) * n + a] = (pr(hi, i, a) - pr(lo, i, a)) / h;
      }
    }
  }
  return rate;
}

void Command(const ReplayConfig& c, const double* p, const double* pr, const double* rate, int n,
             double* v) {
  for (int a = 0; a < n; ++a) {
    double e = p[a] - pr[a];
    if (c.error_limit > 0) e = std::min(std::max(e, -c.error_limit), c.error_limit);
    v[a] = -c.gain * e + rate[a];
  }
}

void InitialState(const ReplayConfig& c, const ActuationModel& model, const double* v_star,
                  double* z) {
  std::vector<double> zero(model.dim(), 0.0);
  model.SteadyState(c.initial_state == ReplayConfig::Initial::kSteady ? v_star : zero.data(), z);
}

void RunClosedLoop(const ReplayConfig& c, const PhaseLog& log, const FilterParams& fp,
                   const std::vector<double>& rate, const ActuationModel& model, ClosedLoop* out) {
  const int n = log.dim, N = log.agents, T = log.samples(), nz = model.state_dim();
  out->p.assign(static_cast<size_t>(T) * N * n, 0.0);
  out->v_c = out->p;
  out->v_star = out->p;
  out->d.assign(static_cast<size_t>(T) * N, 0.0);
  out->status.assign(static_cast<size_t>(T) * N, 0);
  FilterRunner runner(fp, n, N);
  StepperCache steppers(model);
  std::vector<double> pos(static_cast<size_t>(N) * n),
      z(static_cast<size_t>(N) * std::max(nz, 1), 0.0);
  for (int s = 0; s < log.segments(); ++s) {
    const int s0 = log.segment_start[s], s1 = log.segment_start[s + 1];
    std::copy_n(log.p.begin() + static_cast<size_t>(s0) * N * n, N * n, pos.begin());
    for (int i = 0; i < N; ++i) {
      InitialState(c, model, log.v_star.data() + (static_cast<size_t>(s0) * N + i) * n,
                   z.data() + i * nz);
    }
    runner.Reset();
    for (int k = s0; k < s1; ++k) {
      const size_t base = static_cast<size_t>(k) * N * n;
      std::copy(pos.begin(), pos.end(), out->p.begin() + base);
      for (int i = 0; i < N; ++i) {
        Command(c, pos.data() + i * n, log.p_ref.data() + base + i * n, rate.data() + base + i * n,
                n, out->v_c.data() + base + i * n);
      }
      runner.Run(pos.data(), out->v_c.data() + base, out->v_star.data() + base,
                 out->d.data() + static_cast<size_t>(k) * N,
                 out->status.data() + static_cast<size_t>(k) * N);
      if (k + 1 == s1) break;
      const ActuationStepper& step = steppers.For(log.t[k + 1] - log.t[k]);
      for (int i = 0; i < N; ++i)
        step.Step(pos.data() + i * n, z.data() + i * nz, out->v_star.data() + base + i * n);
    }
  }
  out->error.assign(static_cast<size_t>(T) * N, 0.0);
  out->agent_rms.assign(N, 0.0);
  out->agent_max.assign(N, 0.0);
  double sum = 0;
  for (int k = 0; k < T; ++k) {
    for (int i = 0; i < N; ++i) {
      const size_t at = static_cast<size_t>(k) * N + i;
      const double e = Dist(out->p.data() + at * n, log.p.data() + at * n, n);
      out->error[at] = e;
      out->agent_rms[i] += e * e;
      out->agent_max[i] = std::max(out->agent_max[i], e);
      out->max = std::max(out->max, e);
      sum += e * e;
      if (out->status[at] == static_cast<std::int8_t>(FilterStatus::kBraking))
        ++out->braking_samples;
    }
  }
  for (double& r : out->agent_rms) r = std::sqrt(r / T);
  out->rms = std::sqrt(sum / (static_cast<double>(T) * N));
  out->min_distance = MinDistance(log, out->p);
  out->vstar_jump = VstarJumps(log, out->v_star);
}

/// 100 (1 - |y - yhat| / |y - mean y|) over the given values.
double FitPercent(const std::vector<double>& y, const std::vector<double>& yhat) {
  if (y.empty()) return kNaN;
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double num = 0, den = 0;
  for (size_t k = 0; k < y.size(); ++k) {
    num += (y[k] - yhat[k]) * (y[k] - yhat[k]);
    den += (y[k] - mean) * (y[k] - mean);
  }
  return den > 0 ? 100.0 * (1.0 - std::sqrt(num / den)) : kNaN;
}

void RunOpenLoop(const ReplayConfig& c, const PhaseLog& log, const ActuationModel& model,
                 OpenLoop* out) {
  const int n = log.dim, N = log.agents, T = log.samples(), nz = model.state_dim();
  out->p.assign(static_cast<size_t>(T) * N * n, 0.0);
  StepperCache steppers(model);
  std::vector<double> pos(static_cast<size_t>(N) * n),
      z(static_cast<size_t>(N) * std::max(nz, 1), 0.0);
  // Step-mean velocities, pooled per axis and per agent and axis.
  std::vector<std::vector<double>> y(n), yhat(n), ya(static_cast<size_t>(N) * n), yahat(ya.size());
  for (int s = 0; s < log.segments(); ++s) {
    const int s0 = log.segment_start[s], s1 = log.segment_start[s + 1];
    std::copy_n(log.p.begin() + static_cast<size_t>(s0) * N * n, N * n, pos.begin());
    for (int i = 0; i < N; ++i) {
      InitialState(c, model, log.v_star.data() + (static_cast<size_t>(s0) * N + i) * n,
                   z.data() + i * nz);
    }
    for (int k = s0; k < s1; ++k) {
      const size_t base = static_cast<size_t>(k) * N * n;
      std::copy(pos.begin(), pos.end(), out->p.begin() + base);
      if (k + 1 == s1) break;
      const double h = log.t[k + 1] - log.t[k];
      const ActuationStepper& step = steppers.For(h);
      for (int i = 0; i < N; ++i) {
        double before[kMaxDim];
        std::copy_n(pos.data() + i * n, n, before);
        step.Step(pos.data() + i * n, z.data() + i * nz, log.v_star.data() + base + i * n);
        for (int a = 0; a < n; ++a) {
          const double meas = (log.p[base + N * n + i * n + a] - log.p[base + i * n + a]) / h;
          const double pred = (pos[i * n + a] - before[a]) / h;
          y[a].push_back(meas);
          yhat[a].push_back(pred);
          ya[i * n + a].push_back(meas);
          yahat[i * n + a].push_back(pred);
        }
      }
    }
  }
  out->fit.resize(n);
  for (int a = 0; a < n; ++a) out->fit[a] = FitPercent(y[a], yhat[a]);
  out->agent_fit.resize(ya.size());
  for (size_t q = 0; q < ya.size(); ++q) out->agent_fit[q] = FitPercent(ya[q], yahat[q]);
  double sum = 0;
  for (size_t at = 0; at < static_cast<size_t>(T) * N; ++at) {
    const double e = Dist(out->p.data() + at * n, log.p.data() + at * n, n);
    sum += e * e;
  }
  out->position_rms = std::sqrt(sum / (static_cast<double>(T) * N));
}

void RunFilterCheck(const ReplayConfig& c, const PhaseLog& log, const FilterParams& fp,
                    FilterCheck* out) {
  const int n = log.dim, N = log.agents, T = log.samples();
  out->D_s = fp.barrier.D_s;
  out->alpha_V = fp.barrier.alpha_c;
  out->v_star.assign(static_cast<size_t>(T) * N * n, 0.0);
  out->d.assign(static_cast<size_t>(T) * N, 0.0);
  out->status.assign(static_cast<size_t>(T) * N, 0);
  FilterRunner runner(fp, n, N);
  for (int s = 0; s < log.segments(); ++s) {
    runner.Reset();
    for (int k = log.segment_start[s]; k < log.segment_start[s + 1]; ++k) {
      const size_t base = static_cast<size_t>(k) * N * n;
      runner.Run(log.p.data() + base, log.v_c.data() + base, out->v_star.data() + base,
                 out->d.data() + static_cast<size_t>(k) * N,
                 out->status.data() + static_cast<size_t>(k) * N);
    }
  }
  double sum = 0, sum_log = 0;
  long agree = 0;
  for (int k = 0; k < T; ++k) {
    for (int i = 0; i < N; ++i) {
      const size_t at = (static_cast<size_t>(k) * N + i) * n;
      const double e = Dist(out->v_star.data() + at, log.v_star.data() + at, n);
      sum += e * e;
      sum_log += std::pow(Norm(log.v_star.data() + at, n), 2);
      if (e > out->max) out->max = e, out->max_time = log.t[k], out->max_agent = i;
      if (e <= c.agree_tolerance) ++agree;
      const bool al = Dist(log.v_star.data() + at, log.v_c.data() + at, n) > c.agree_tolerance;
      const bool ar = Dist(out->v_star.data() + at, log.v_c.data() + at, n) > c.agree_tolerance;
      out->active_logged += al;
      out->active_recomputed += ar;
      out->active_both += al && ar;
      ++out->count;
    }
  }
  out->rms = std::sqrt(sum / out->count);
  out->logged_rms = std::sqrt(sum_log / out->count);
  out->agree_fraction = static_cast<double>(agree) / out->count;
  out->vstar_jump = VstarJumps(log, out->v_star);
}

}  // namespace

bool ReadReplayLog(const ReplayConfig& c, std::vector<PhaseLog>* out,
                   std::vector<LoadMessage>* errors, std::vector<LoadMessage>* warnings) {
  out->clear();
  const int n = c.dim();
  std::vector<std::string> wanted = {c.phase, c.agent, c.time};
  for (const auto* cols : {&c.position, &c.reference, &c.command, &c.safe_velocity}) {
    wanted.insert(wanted.end(), cols->begin(), cols->end());
  }
  const int col_ds = c.D_s_column.empty() ? -1 : static_cast<int>(wanted.size());
  if (col_ds >= 0) wanted.push_back(c.D_s_column);
  const int col_alpha = c.alpha_column.empty() ? -1 : static_cast<int>(wanted.size());
  if (col_alpha >= 0) wanted.push_back(c.alpha_column);
  // A column named twice (e.g. one column for both axes) is read once.
  std::vector<std::string> unique;
  std::vector<int> index(wanted.size());
  for (size_t q = 0; q < wanted.size(); ++q) {
    auto it = std::find(unique.begin(), unique.end(), wanted[q]);
    index[q] = static_cast<int>(it - unique.begin());
    if (it == unique.end()) unique.push_back(wanted[q]);
  }
  LogTable table;
  std::vector<LoadMessage> errs;
  if (!ReadTextTable(c.log_file, c.delimiter, unique, &table, &errs)) {
    for (LoadMessage& e : errs) e.message += " (needed by " + c.config_file + ": log)";
    errors->insert(errors->end(), errs.begin(), errs.end());
    return false;
  }
  auto val = [&](int row, int q) { return table.at(row, index[q]); };
  const int c_p = 3, c_pr = 3 + n, c_vc = 3 + 2 * n, c_vs = 3 + 3 * n;
  const size_t errors_before = errors->size();
  for (const ReplayPhaseSpec& spec : c.phases) {
    const std::string label = PhaseLabel(c, spec);
    std::vector<int> rows;
    for (int r = 0; r < table.rows(); ++r) {
      if (val(r, 0) == spec.value) rows.push_back(r);
    }
    if (rows.empty()) {
      errors->push_back(
          At(c.config_file, spec.place, label + ": the log " + c.log_file + " has no such rows"));
      continue;
    }
    PhaseLog log;
    log.spec = spec;
    log.dim = n;
    for (int r : rows) {
      const double id = val(r, 1);
      if (!std::isfinite(id)) {
        errors->push_back(table.Where(r, index[1], "agent id is not a number"));
        break;
      }
      if (std::find(log.agent_ids.begin(), log.agent_ids.end(), id) == log.agent_ids.end()) {
        log.agent_ids.push_back(id);
      }
    }
    std::sort(log.agent_ids.begin(), log.agent_ids.end());
    log.agents = static_cast<int>(log.agent_ids.size());
    if (log.agents != c.agents) {
      std::string ids;
      for (double id : log.agent_ids) ids += (ids.empty() ? "" : ", ") + Num(id);
      errors->push_back(At(c.config_file, c.agents_place,
                           label + ": the log has " + std::to_string(log.agents) + " agents (" +
                               c.agent + " = " + ids + "), the config expects " +
                               std::to_string(c.agents)));
      continue;
    }
    const int N = log.agents;
    // Samples: consecutive rows of one time, each agent exactly once.
    bool bad = false;
    size_t q = 0;
    while (q < rows.size() && !bad) {
      const int r0 = rows[q];
      const double t0 = val(r0, 2);
      std::vector<int> member(N, -1);
      size_t e = q;
      while (e < rows.size()) {
        const int r = rows[e];
        const int i = static_cast<int>(
            std::lower_bound(log.agent_ids.begin(), log.agent_ids.end(), val(r, 1)) -
            log.agent_ids.begin());
        if (member[i] >= 0 || !(std::fabs(val(r, 2) - t0) <= 1e-6 * std::max(1.0, std::fabs(t0))))
          break;
        member[i] = r;
        ++e;
      }
      const int present = static_cast<int>(
          std::count_if(member.begin(), member.end(), [](int r) { return r >= 0; }));
      if (present < N) {
        std::string missing;
        for (int i = 0; i < N; ++i) {
          if (member[i] < 0) missing += (missing.empty() ? "" : ", ") + Num(log.agent_ids[i]);
        }
        errors->push_back(table.Where(
            r0, index[2],
            label + ": the sample at " + c.time + " = " + Num(t0) + " has " +
                std::to_string(present) + " of the " + std::to_string(N) + " agents (missing " +
                c.agent + " = " + missing + "); every sample must hold every agent once"));
        bad = true;
        break;
      }
      if (!log.t.empty() && !(t0 > log.t.back())) {
        errors->push_back(table.Where(r0, index[2],
                                      label + ": time " + Num(t0) +
                                          " does not increase (previous " + Num(log.t.back()) +
                                          ")"));
        bad = true;
        break;
      }
      log.t.push_back(t0);
      log.line.push_back(table.line[r0]);
      for (int i = 0; i < N && !bad; ++i) {
        const int r = member[i];
        for (int base : {c_p, c_pr, c_vc, c_vs}) {
          for (int a = 0; a < n; ++a) {
            const double x = val(r, base + a);
            if (!std::isfinite(x)) {
              errors->push_back(table.Where(r, index[base + a], label + ": not a finite number"));
              bad = true;
            }
            std::vector<double>& dst = base == c_p    ? log.p
                                       : base == c_pr ? log.p_ref
                                       : base == c_vc ? log.v_c
                                                      : log.v_star;
            dst.push_back(x);
          }
        }
      }
      q = e;
    }
    if (bad) continue;
    // Segments.
    log.segment_start.push_back(0);
    for (int k = 1; k < log.samples(); ++k) {
      if (log.t[k] - log.t[k - 1] > c.max_gap) log.segment_start.push_back(k);
    }
    log.segment_start.push_back(log.samples());
    for (int s = 0; s < log.segments(); ++s) {
      if (log.segment_start[s + 1] - log.segment_start[s] < 2) {
        errors->push_back({c.log_file, log.line[log.segment_start[s]], 0, "",
                           label + ": a segment (steps longer than max_gap = " + Num(c.max_gap) +
                               " s cut the phase) has a single sample; at least 2 are needed"});
        bad = true;
      }
    }
    // Filter parameters from the log's columns.
    log.D_s = c.D_s;
    log.alpha_V = c.alpha_V;
    for (auto [col, dst, logged, what] :
         {std::make_tuple(col_ds, &log.D_s, &log.D_s_logged, "D_s"),
          std::make_tuple(col_alpha, &log.alpha_V, &log.alpha_logged, "alpha_V")}) {
      if (col < 0) continue;
      const double first = val(rows[0], col);
      if (!(first > 0) || !std::isfinite(first)) {
        errors->push_back(
            table.Where(rows[0], index[col], label + ": " + what + " must be a finite number > 0"));
        bad = true;
        continue;
      }
      *dst = first;
      *logged = true;
      for (int r : rows) {
        if (val(r, col) != first) {
          warnings->push_back(table.Where(
              r, index[col],
              label + ": " + what + " changes inside the phase; the replay uses the first value " +
                  Num(first),
              true));
          break;
        }
      }
    }
    if (bad) continue;
    const Problems ps = MakeFilterParams(c, log, log.D_s, log.alpha_V).Validate(n);
    for (const Problem& p : ps) {
      LoadMessage m =
          At(c.config_file, spec.place, label + ": filter " + p.path + ": " + p.message, p.warning);
      (p.warning ? warnings : errors)->push_back(m);
    }
    if (HasErrors(ps)) continue;
    out->push_back(std::move(log));
  }
  return errors->size() == errors_before;
}

bool BuildReplayModels(const ReplayConfig& c, std::vector<ReplayModel>* out,
                       std::vector<LoadMessage>* errors) {
  out->clear();
  const int n = c.dim();
  bool ok = true;
  for (const ReplayModelSpec& m : c.models) {
    ReplayModel rm;
    rm.name = m.name;
    if (m.kind == ReplayModelSpec::Kind::kIdeal) {
      rm.source = "ideal (v = v*)";
      rm.model = MakeIdealModel(n);
    } else if (m.kind == ReplayModelSpec::Kind::kPaper) {
      if (n != 2) {
        errors->push_back(
            At(c.config_file, m.place,
               "the paper's model is planar; the log has " + std::to_string(n) + " axes"));
        ok = false;
        continue;
      }
      Eigen::MatrixXd A, B, C;
      CrazyflieModel(&A, &B, &C);
      rm.source = "paper (SPEC section 4)";
      rm.model = MakeLinearModel(A, B, C);
    } else {
      LinearModelFile f;
      std::vector<LoadMessage> errs;
      if (!ReadModelFile(m.file, &f, &errs)) {
        errors->insert(errors->end(), errs.begin(), errs.end());
        ok = false;
        continue;
      }
      if (f.C.rows() != n) {
        errors->push_back(At(c.config_file, m.place,
                             m.file + ": the model has " + std::to_string(f.C.rows()) +
                                 " outputs; the log has " + std::to_string(n) + " axes"));
        ok = false;
        continue;
      }
      const Problems ps = ValidateLinear(f.A, f.B, f.C, n);
      if (HasErrors(ps)) {
        for (const Problem& p : ps)
          errors->push_back(At(c.config_file, m.place, m.file + ": " + p.path + ": " + p.message));
        ok = false;
        continue;
      }
      rm.source = m.file;
      rm.model = MakeLinearModel(f.A, f.B, f.C);
    }
    out->push_back(std::move(rm));
  }
  return ok;
}

PhaseReplay ReplayPhase(const ReplayConfig& c, const PhaseLog& log,
                        const std::vector<ReplayModel>& models) {
  PhaseReplay out;
  out.log = &log;
  out.filter = MakeFilterParams(c, log, log.D_s, log.alpha_V);
  const int n = log.dim, N = log.agents, T = log.samples();
  out.min_distance_measured = MinDistance(log, log.p);
  out.vstar_jump_logged = VstarJumps(log, log.v_star);
  const std::vector<double> rate = ReferenceRates(c, log);
  double sum = 0;
  for (int k = 0; k < T; ++k) {
    for (int i = 0; i < N; ++i) {
      const size_t at = (static_cast<size_t>(k) * N + i) * n;
      double v[kMaxDim];
      Command(c, log.p.data() + at, log.p_ref.data() + at, rate.data() + at, n, v);
      const double e = Dist(v, log.v_c.data() + at, n);
      sum += e * e;
      out.command_max = std::max(out.command_max, e);
    }
  }
  out.command_rms = std::sqrt(sum / (static_cast<double>(T) * N));
  RunFilterCheck(c, log, out.filter, &out.check);
  if (!c.search_D_s.empty() && !c.search_alpha_V.empty()) {
    FilterSearch& s = out.search;
    s.D_s = c.search_D_s;
    s.alpha_V = c.search_alpha_V;
    s.best_rms = std::numeric_limits<double>::infinity();
    for (double ds : s.D_s) {
      for (double al : s.alpha_V) {
        FilterCheck fc;
        FilterParams fp = MakeFilterParams(c, log, ds, al);
        if (HasErrors(fp.Validate(n))) {
          s.rms.push_back(kNaN);
          continue;
        }
        RunFilterCheck(c, log, fp, &fc);
        s.rms.push_back(fc.rms);
        if (fc.rms < s.best_rms) {
          s.best_rms = fc.rms;
          s.best_D_s = ds;
          s.best_alpha_V = al;
          s.best_agree_fraction = fc.agree_fraction;
        }
      }
    }
  }
  for (const ReplayModel& m : models) {
    ModelReplay mr;
    mr.name = m.name;
    mr.source = m.source;
    RunClosedLoop(c, log, out.filter, rate, *m.model, &mr.closed);
    if (!out.search.rms.empty() && std::isfinite(out.search.best_rms)) {
      mr.has_matched = true;
      RunClosedLoop(c, log, MakeFilterParams(c, log, out.search.best_D_s, out.search.best_alpha_V),
                    rate, *m.model, &mr.matched);
    }
    RunOpenLoop(c, log, *m.model, &mr.open);
    out.models.push_back(std::move(mr));
  }
  return out;
}

// ---------------------------------------------------------------------------
// Output.

namespace {

/// "segment 1 (from 37.00 s): 10.027 at 49.25 s (+12.25 s), ..." per segment.
std::string PeakList(const PhaseLog& log, const std::vector<Peak>& v) {
  std::ostringstream o;
  const int N = log.agents;
  for (int s = 0; s < log.segments(); ++s) {
    const double t0 = log.t[log.segment_start[s]];
    char buf[96];
    std::snprintf(buf, sizeof(buf), "%ssegment %d (from %.2f s):", s ? "; " : "", s + 1, t0);
    o << buf;
    for (int i = 0; i < N; ++i) {
      const Peak& p = v[static_cast<size_t>(s) * N + i];
      std::snprintf(buf, sizeof(buf), "%s %.3f at %.2f s (+%.2f)", i ? "," : "", p.value, p.time,
                    p.time - t0);
      o << buf;
    }
  }
  return o.str();
}

Json PeakJson(const Peak& p) { return {{"value", p.value}, {"time", p.time}}; }

Json PeaksJson(const std::vector<Peak>& v) {
  Json j = Json::array();
  for (const Peak& p : v) j.push_back(PeakJson(p));
  return j;
}

Json ClosedLoopJson(const ClosedLoop& c) {
  return {{"rms", c.rms},
          {"max", c.max},
          {"agent_rms", c.agent_rms},
          {"agent_max", c.agent_max},
          {"min_distance", PeakJson(c.min_distance)},
          {"braking_samples", c.braking_samples},
          {"vstar_jump", PeaksJson(c.vstar_jump)}};
}

}  // namespace

std::string ReplayText(const ReplayConfig& c, const std::vector<PhaseReplay>& phases) {
  std::ostringstream o;
  char buf[512];
  o << "replay of " << c.log_file << " (" << c.agents << " agents; v^c = -" << Num(c.gain)
    << (c.error_limit > 0 ? " sat_" + Num(c.error_limit) + "(p - p^r)" : std::string(" (p - p^r)"))
    << " + dp^r/dt, " << ToString(c.reference_rate) << " difference)\n";
  for (const PhaseReplay& ph : phases) {
    const PhaseLog& log = *ph.log;
    std::snprintf(buf, sizeof(buf),
                  "\n%s: filter %s, D = %g, D_s = %g%s, alpha_V = %g%s, delta = %g; %d samples, %d "
                  "segment(s), "
                  "t = %.2f .. %.2f s\n",
                  PhaseLabel(c, log.spec).c_str(), ToString(log.spec.filter), c.D, log.D_s,
                  log.D_s_logged ? " (log)" : "", log.alpha_V, log.alpha_logged ? " (log)" : "",
                  c.delta, log.samples(), log.segments(), log.t.front(), log.t.back());
    o << buf;
    std::snprintf(buf, sizeof(buf), "  measured min distance %.4f m at %.2f s\n",
                  ph.min_distance_measured.value, ph.min_distance_measured.time);
    o << buf;
    o << "  logged v* jump per agent (max |dv*|/h, m/s^2, time since the segment's start): "
      << PeakList(log, ph.vstar_jump_logged) << "\n";
    std::snprintf(buf, sizeof(buf),
                  "  command check: |v^c recomputed - logged| rms %.4g, max %.4g m/s\n",
                  ph.command_rms, ph.command_max);
    o << buf;
    const FilterCheck& f = ph.check;
    std::snprintf(buf, sizeof(buf),
                  "  filter check (v* from logged p, v^c): rms %.4g m/s (logged |v*| rms %.4g), "
                  "max %.4g m/s at "
                  "%.2f s (agent %d); %.1f %% of agent-samples within %g m/s; active logged %ld, "
                  "recomputed %ld, "
                  "both %ld of %ld\n",
                  f.rms, f.logged_rms, f.max, f.max_time, f.max_agent, 100.0 * f.agree_fraction,
                  c.agree_tolerance, f.active_logged, f.active_recomputed, f.active_both, f.count);
    o << buf;
    o << "  recomputed v* jump per agent: " << PeakList(log, f.vstar_jump) << "\n";
    if (!ph.search.rms.empty()) {
      std::snprintf(buf, sizeof(buf),
                    "  parameter search over %zu x %zu (D_s, alpha_V): best D_s = %g, alpha_V = "
                    "%g: rms %.4g m/s, "
                    "%.1f %% within tolerance\n",
                    ph.search.D_s.size(), ph.search.alpha_V.size(), ph.search.best_D_s,
                    ph.search.best_alpha_V, ph.search.best_rms,
                    100.0 * ph.search.best_agree_fraction);
      o << buf;
    }
    for (const ModelReplay& m : ph.models) {
      o << "  model " << m.name << " (" << m.source << ")\n";
      std::snprintf(
          buf, sizeof(buf),
          "    closed loop: position error rms %.4f m, max %.4f m; min distance %.4f m at %.2f s "
          "(measured %.4f m); braking samples %ld\n",
          m.closed.rms, m.closed.max, m.closed.min_distance.value, m.closed.min_distance.time,
          ph.min_distance_measured.value, m.closed.braking_samples);
      o << buf;
      o << "      per agent rms / max (m):";
      for (int i = 0; i < log.agents; ++i) {
        std::snprintf(buf, sizeof(buf), " %.4f / %.4f", m.closed.agent_rms[i],
                      m.closed.agent_max[i]);
        o << buf << (i + 1 < log.agents ? "," : "");
      }
      o << "\n      simulated v* jump per agent: " << PeakList(log, m.closed.vstar_jump) << "\n";
      if (m.has_matched) {
        std::snprintf(buf, sizeof(buf),
                      "    closed loop with the search's D_s = %g, alpha_V = %g: position error "
                      "rms %.4f m, max %.4f m; "
                      "min distance %.4f m at %.2f s\n",
                      ph.search.best_D_s, ph.search.best_alpha_V, m.matched.rms, m.matched.max,
                      m.matched.min_distance.value, m.matched.min_distance.time);
        o << buf << "      per agent rms / max (m):";
        for (int i = 0; i < log.agents; ++i) {
          std::snprintf(buf, sizeof(buf), " %.4f / %.4f", m.matched.agent_rms[i],
                        m.matched.agent_max[i]);
          o << buf << (i + 1 < log.agents ? "," : "");
        }
        o << "\n      simulated v* jump per agent: " << PeakList(log, m.matched.vstar_jump) << "\n";
      }
      o << "    open loop (logged v*): fit % of step-mean velocity";
      for (int a = 0; a < log.dim; ++a) {
        std::snprintf(buf, sizeof(buf), " %s%.1f", a ? "/ " : "", m.open.fit[a]);
        o << buf;
      }
      std::snprintf(buf, sizeof(buf), "; position error rms %.4f m\n", m.open.position_rms);
      o << buf;
    }
  }
  return o.str();
}

std::string ReplayJson(const ReplayConfig& c, const std::vector<PhaseReplay>& phases) {
  Json j;
  j["log"] = c.log_file;
  j["agents"] = c.agents;
  j["gain"] = c.gain;
  j["reference_rate"] = ToString(c.reference_rate);
  j["error_limit"] = c.error_limit;
  Json& phases_json = j["phases"] = Json::array();
  for (const PhaseReplay& ph : phases) {
    const PhaseLog& log = *ph.log;
    const FilterCheck& f = ph.check;
    Json& pj = phases_json.emplace_back();
    pj["name"] = log.spec.name;
    pj["value"] = log.spec.value;
    pj["filter"] = ToString(log.spec.filter);
    pj["D"] = c.D;
    pj["D_s"] = log.D_s;
    pj["alpha_V"] = log.alpha_V;
    pj["samples"] = log.samples();
    pj["segments"] = log.segments();
    pj["t_start"] = log.t.front();
    pj["t_end"] = log.t.back();
    pj["min_distance_measured"] = PeakJson(ph.min_distance_measured);
    pj["vstar_jump_logged"] = PeaksJson(ph.vstar_jump_logged);
    pj["command_check"] = {{"rms", ph.command_rms}, {"max", ph.command_max}};
    pj["filter_check"] = {{"rms", f.rms},
                          {"max", f.max},
                          {"max_time", f.max_time},
                          {"max_agent", f.max_agent},
                          {"agree_fraction", f.agree_fraction},
                          {"tolerance", c.agree_tolerance},
                          {"logged_rms", f.logged_rms},
                          {"active_logged", f.active_logged},
                          {"active_recomputed", f.active_recomputed},
                          {"active_both", f.active_both},
                          {"count", f.count},
                          {"vstar_jump", PeaksJson(f.vstar_jump)}};
    if (!ph.search.rms.empty()) {
      pj["search"] = {{"D_s", ph.search.D_s},
                      {"alpha_V", ph.search.alpha_V},
                      {"rms", ph.search.rms},
                      {"best_D_s", ph.search.best_D_s},
                      {"best_alpha_V", ph.search.best_alpha_V},
                      {"best_rms", ph.search.best_rms},
                      {"best_agree_fraction", ph.search.best_agree_fraction}};
    }
    Json& models = pj["models"] = Json::array();
    for (const ModelReplay& mr : ph.models) {
      Json& mj = models.emplace_back();
      mj["name"] = mr.name;
      mj["source"] = mr.source;
      mj["closed_loop"] = ClosedLoopJson(mr.closed);
      if (mr.has_matched) {
        Json matched = {{"D_s", ph.search.best_D_s}, {"alpha_V", ph.search.best_alpha_V}};
        matched.update(ClosedLoopJson(mr.matched));
        mj["closed_loop_matched"] = matched;
      }
      mj["open_loop"] = {{"fit", mr.open.fit},
                         {"agent_fit", mr.open.agent_fit},
                         {"position_rms", mr.open.position_rms}};
    }
  }
  return DumpJson(j);
}

bool WriteReplayH5(const std::string& path, const ReplayConfig& c,
                   const std::vector<PhaseReplay>& phases, std::string* error) {
  H5Writer w(path);
  w.Attr("/", "log", c.log_file);
  w.Attr("/", "config", c.config_file);
  w.Attr("/", "gain", c.gain);
  w.Attr("/", "reference_rate", std::string(ToString(c.reference_rate)));
  w.Attr("/", "error_limit", c.error_limit);
  std::vector<std::string> names;
  for (const PhaseReplay& ph : phases) names.push_back(ph.log->spec.name);
  w.Attr("/", "phases", names);
  for (const PhaseReplay& ph : phases) {
    const PhaseLog& log = *ph.log;
    const std::uint64_t T = log.samples(), N = log.agents, n = log.dim;
    const std::string g = "/" + log.spec.name;
    w.Group(g);
    w.Attr(g, "value", log.spec.value);
    w.Attr(g, "filter", std::string(ToString(log.spec.filter)));
    w.Attr(g, "D", c.D);
    w.Attr(g, "D_s", log.D_s);
    w.Attr(g, "alpha_V", log.alpha_V);
    w.Attr(g, "delta", c.delta);
    w.Attr(g, "min_distance_measured", ph.min_distance_measured.value);
    w.Attr(g, "min_distance_measured_time", ph.min_distance_measured.time);
    w.Attr(g, "command_check_rms", ph.command_rms);
    w.Attr(g, "command_check_max", ph.command_max);
    std::vector<double> jt, jv;
    for (const Peak& p : ph.vstar_jump_logged) jv.push_back(p.value), jt.push_back(p.time);
    w.Attr(g, "vstar_jump_logged", jv);
    w.Attr(g, "vstar_jump_logged_time", jt);
    // Every dataset with its units (SI, "1" when dimensionless), as in traces.
    auto write = [&w](const std::string& name, const std::vector<std::uint64_t>& dims,
                      const auto* data, const std::string& units) {
      w.Write(name, dims, data);
      w.Units(name, units);
    };
    write(g + "/t", {T}, log.t.data(), "s");
    std::vector<std::int32_t> seg(log.segment_start.begin(), log.segment_start.end());
    write(g + "/segment_start", {seg.size()}, seg.data(), "1");
    write(g + "/p", {T, N, n}, log.p.data(), "m");
    write(g + "/p_ref", {T, N, n}, log.p_ref.data(), "m");
    write(g + "/v_c", {T, N, n}, log.v_c.data(), "m/s");
    write(g + "/v_star", {T, N, n}, log.v_star.data(), "m/s");
    const std::string fc = g + "/filter_check";
    w.Group(fc);
    const FilterCheck& f = ph.check;
    write(fc + "/v_star", {T, N, n}, f.v_star.data(), "m/s");
    write(fc + "/d", {T, N}, f.d.data(), "1");
    write(fc + "/status", {T, N}, f.status.data(), "1");
    w.Attr(fc, "rms", f.rms);
    w.Attr(fc, "max", f.max);
    w.Attr(fc, "max_time", f.max_time);
    w.Attr(fc, "agree_fraction", f.agree_fraction);
    w.Attr(fc, "tolerance", c.agree_tolerance);
    if (!ph.search.rms.empty()) {
      const std::string s = g + "/search";
      w.Group(s);
      write(s + "/D_s", {ph.search.D_s.size()}, ph.search.D_s.data(), FieldUnit("safety.D_s"));
      write(s + "/alpha_V", {ph.search.alpha_V.size()}, ph.search.alpha_V.data(),
            FieldUnit("safety.alpha_V"));
      write(s + "/rms", {ph.search.D_s.size(), ph.search.alpha_V.size()}, ph.search.rms.data(),
            "m/s");
      w.Attr(s, "best_D_s", ph.search.best_D_s);
      w.Attr(s, "best_alpha_V", ph.search.best_alpha_V);
      w.Attr(s, "best_rms", ph.search.best_rms);
    }
    w.Group(g + "/models");
    std::vector<std::string> model_names;
    for (const ModelReplay& m : ph.models) model_names.push_back(m.name);
    w.Attr(g, "models", model_names);
    for (const ModelReplay& m : ph.models) {
      const std::string mg = g + "/models/" + m.name;
      w.Group(mg);
      w.Attr(mg, "source", m.source);
      auto closed = [&](const std::string& cl, const ClosedLoop& x) {
        w.Group(cl);
        write(cl + "/p", {T, N, n}, x.p.data(), "m");
        write(cl + "/v_c", {T, N, n}, x.v_c.data(), "m/s");
        write(cl + "/v_star", {T, N, n}, x.v_star.data(), "m/s");
        write(cl + "/d", {T, N}, x.d.data(), "1");
        write(cl + "/status", {T, N}, x.status.data(), "1");
        write(cl + "/error", {T, N}, x.error.data(), "m");
        w.Attr(cl, "rms", x.rms);
        w.Attr(cl, "max", x.max);
        w.Attr(cl, "agent_rms", x.agent_rms);
        w.Attr(cl, "agent_max", x.agent_max);
        w.Attr(cl, "min_distance", x.min_distance.value);
        w.Attr(cl, "min_distance_time", x.min_distance.time);
        std::vector<double> st, sv;
        for (const Peak& p : x.vstar_jump) sv.push_back(p.value), st.push_back(p.time);
        w.Attr(cl, "vstar_jump", sv);
        w.Attr(cl, "vstar_jump_time", st);
      };
      closed(mg + "/closed_loop", m.closed);
      if (m.has_matched) {
        closed(mg + "/closed_loop_matched", m.matched);
        w.Attr(mg + "/closed_loop_matched", "D_s", ph.search.best_D_s);
        w.Attr(mg + "/closed_loop_matched", "alpha_V", ph.search.best_alpha_V);
      }
      const std::string ol = mg + "/open_loop";
      w.Group(ol);
      write(ol + "/p", {T, N, n}, m.open.p.data(), "m");
      w.Attr(ol, "fit", m.open.fit);
      w.Attr(ol, "agent_fit", m.open.agent_fit);
      w.Attr(ol, "position_rms", m.open.position_rms);
    }
  }
  if (!w.Commit()) {
    *error = w.error();
    return false;
  }
  return true;
}

}  // namespace safeqp::ident
