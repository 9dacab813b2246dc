#include "safeqp/ident/identify.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <sstream>
#include <system_error>
#include <thread>

#include "safeqp/ident/delay.h"
#include "safeqp/ident/json.h"
#include "safeqp/ident/model_file.h"
#include "safeqp/io/h5_writer.h"

namespace safeqp::ident {

namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

/// BIC, AIC (N scalar residuals, k free parameters) and the headline fits of
/// a fitted and evaluated order.
void Score(OrderResult* o) {
  const double N = o->fit.residuals, k = o->fit.free_parameters;
  const double sse = std::max(2.0 * o->fit.final_cost, 1e-300);
  o->bic = N * std::log(sse / N) + k * std::log(N);
  o->aic = N * std::log(sse / N) + 2.0 * k;
  o->est_fit = o->eval.set[0].MeanFit(true);
  o->val_fit = o->eval.set[1].MeanFit(true);
}

std::string F(double v, int prec = 4) { return std::isnan(v) ? "-" : FormatNumber(v, prec); }

std::string Fixed(double v, int decimals) {
  if (std::isnan(v)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string Pad(const std::string& s, int w) {
  return s.size() >= static_cast<size_t>(w) ? s : s + std::string(w - s.size(), ' ');
}

std::string LPad(const std::string& s, int w) {
  return s.size() >= static_cast<size_t>(w) ? s : std::string(w - s.size(), ' ') + s;
}

std::string ModelName(const std::string& file, const LinearModelFile& m) {
  if (!m.name.empty()) return m.name;
  const auto slash = file.rfind('/');
  return slash == std::string::npos ? file : file.substr(slash + 1);
}

}  // namespace

IdentifyOutcome Identify(const IdentConfig& config, IdentifyReport* r,
                         std::vector<LoadMessage>* errors) {
  const auto t0 = std::chrono::steady_clock::now();
  *r = IdentifyReport();
  r->config = config;
  if (!LoadDataset(config, &r->data, errors, &r->warnings)) return IdentifyOutcome::kBadInput;
  r->seconds_load = Seconds(t0);
  const Dataset& data = r->data;
  // Comparison models must load and match the data's dimension.
  for (const std::string& file : config.compare) {
    LinearModelFile m;
    std::vector<LoadMessage> errs;
    if (!ReadModelFile(file, &m, &errs)) {
      errors->insert(errors->end(), errs.begin(), errs.end());
      continue;
    }
    if (m.B.cols() != data.m || m.C.rows() != data.p) {
      errors->push_back({config.config_file, 0, 0, "compare",
                         file + ": the model has " + std::to_string(m.B.cols()) + " inputs and " +
                             std::to_string(m.C.rows()) + " outputs; the data has " +
                             std::to_string(data.m) + " and " + std::to_string(data.p)});
      continue;
    }
    Comparison c;
    c.file = file;
    c.name = ModelName(file, m);
    c.A = m.A;
    c.B = m.B;
    c.C = m.C;
    r->compared.push_back(std::move(c));
  }
  if (!errors->empty()) return IdentifyOutcome::kBadInput;

  const ModelConfig& mc = config.model;
  // A delay must leave every segment some samples driven by its own inputs.
  if (mc.delay_max > 0) {
    const Segment* shortest = nullptr;
    for (const Segment& seg : data.segments) {
      if (!shortest || seg.samples() < shortest->samples()) shortest = &seg;
    }
    if (shortest && mc.delay_max >= shortest->samples()) {
      errors->push_back({config.config_file, mc.delay_line, mc.delay_column, "model.delay",
                         "a delay of " + std::to_string(mc.delay_max) +
                             " samples is not shorter than the record: the shortest segment (" +
                             data.file + " lines " + std::to_string(shortest->first_line) + "-" +
                             std::to_string(shortest->last_line) + ") has " +
                             std::to_string(shortest->samples()) + " samples"});
      return IdentifyOutcome::kBadInput;
    }
  }
  // Coupled: one MIMO fit per (delay, order). Diagonal: one SISO fit per axis,
  // delay and order (axis a: input a -> output a), assembled block-diagonally.
  const bool diagonal = mc.structure == ModelConfig::Structure::kDiagonal;
  const int axes = diagonal ? data.p : 1;
  const int delays = mc.delay_max - mc.delay_min + 1;
  std::string first_why;
  // Per (axis, delay): the data the fits see, and its subspace step.
  std::vector<Dataset> axis_data(axes * delays);
  std::vector<SubspaceData> axis_subspace(axes * delays);
  for (int ad = 0; ad < axes * delays; ++ad) {
    const int a = ad / delays, delay = mc.delay_min + ad % delays;
    Dataset& sub = axis_data[ad];
    sub = delay > 0 ? DelayedInputs(data, std::vector<int>(data.m, delay)) : data;
    if (diagonal) {
      sub.m = sub.p = 1;
      sub.input_names = {data.input_names[a]};
      sub.output_names = {data.output_names[a]};
      for (Segment& seg : sub.segments) {
        seg.u = Eigen::MatrixXd(seg.u.col(a));
        seg.y = Eigen::MatrixXd(seg.y.col(a));
      }
    }
    const int p = sub.p;
    // Default horizon: max(ceil(2.5 nz_max / p) + 2, 15) block rows, reduced (down
    // to ceil(nz_max / p) + 1) while the data has too few Hankel columns for it.
    const int horizon =
        mc.horizon > 0 ? mc.horizon : std::max((5 * mc.order_max + 2 * p - 1) / (2 * p) + 2, 15);
    SubspaceData sd = Moesp(sub, horizon);
    for (int h = horizon - 1; !sd.ok && mc.horizon == 0 && h >= (mc.order_max + p - 1) / p + 1;
         --h) {
      SubspaceData smaller = Moesp(sub, h);
      if (smaller.ok) sd = smaller;
    }
    if (!sd.ok && ad % delays == 0) {
      r->warnings.push_back({config.config_file, 0, 0, "model.horizon",
                             sd.why + "; the fit starts from generic poles instead", true});
    }
    if (ad == 0) r->subspace = sd;
    axis_subspace[ad] = std::move(sd);
  }
  // Every (axis, order) fit is independent: they run on `threads` workers, each
  // Ceres solve single-threaded, so the numbers do not depend on the thread
  // count (Ceres' own threads would change the summation order of the cost).
  const int orders = mc.order_max - mc.order_min + 1;
  std::vector<OrderResult> fits(static_cast<std::size_t>(axes * delays * orders));
  std::vector<int> schedule(fits.size());
  for (std::size_t j = 0; j < schedule.size(); ++j) schedule[j] = static_cast<int>(j);
  // Largest orders first: they take longest.
  std::stable_sort(schedule.begin(), schedule.end(),
                   [&](int x, int y) { return x % orders > y % orders; });
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    for (std::size_t k = next++; k < schedule.size(); k = next++) {
      const int j = schedule[k];
      const int ad = j / orders, a = ad / delays;
      const Dataset& sub = axis_data[ad];
      OrderResult& o = fits[static_cast<std::size_t>(j)];
      o.order = mc.order_min + j % orders;
      o.axis = diagonal ? a : -1;
      o.delay = mc.delay_min + ad % delays;
      FitOptions fo;
      fo.order = o.order;
      fo.unit_dc = mc.unit_dc_gain;
      fo.offset = mc.offset;
      fo.feedthrough = mc.feedthrough;
      fo.increments = mc.increments;
      fo.sigma_min = mc.min_damping_rate;
      fo.max_iterations = mc.max_iterations;
      fo.threads = 1;
      fo.function_tolerance = mc.function_tolerance;
      fo.starts = mc.starts;
      fo.start_iterations = mc.start_iterations;
      try {  // An exception must not escape a worker thread (std::terminate).
        o.ok = FitModel(sub, axis_subspace[ad], fo, &o.fit, &o.why);
        if (!o.ok) continue;
        o.eval = EvaluateModel(mc.name, o.fit.A, o.fit.B, o.fit.C, sub, mc.offset, mc.increments,
                               o.fit.D);
      } catch (const std::exception& e) {
        o.ok = false;
        o.why = "order " + std::to_string(o.order) + ": " + e.what();
        continue;
      } catch (...) {
        o.ok = false;
        o.why = "order " + std::to_string(o.order) + ": the fit failed with an unknown exception";
        continue;
      }
      Score(&o);
    }
  };
  const int workers = std::max(1, std::min<int>(mc.threads, static_cast<int>(fits.size())));
  std::vector<std::thread> pool;
  try {
    for (int w = 1; w < workers; ++w) pool.emplace_back(worker);
  } catch (const std::system_error&) {
    // No more threads: the ones started and this one do all the fits.
  }
  worker();
  for (std::thread& t : pool) t.join();
  // Selection over (delay, order) per axis, in (axis, delay, order) order.
  for (int a = 0; a < axes; ++a) {
    int chosen = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < delays * orders; ++k) {
      OrderResult& o = fits[static_cast<std::size_t>(a * delays * orders + k)];
      if (o.ok) {
        double score = o.bic;
        if (mc.selection == ModelConfig::Selection::kAic) score = o.aic;
        if (mc.selection == ModelConfig::Selection::kValidation) {
          score = std::isnan(o.val_fit) ? std::numeric_limits<double>::infinity() : -o.val_fit;
        }
        if (chosen < 0 || score < best) {
          best = score;
          chosen = static_cast<int>(r->orders.size());
        }
      } else if (first_why.empty()) {
        first_why = o.why;
      }
      r->orders.push_back(std::move(o));
    }
    if (chosen < 0) {
      errors->push_back({data.file, 0, 0, "", first_why});
      return IdentifyOutcome::kBadInput;
    }
    r->chosen.push_back(chosen);
  }
  // The model: the chosen order, or the axes' chosen models assembled.
  OrderResult& m = r->model;
  for (int a = 0; a < data.m; ++a) r->delay.push_back(r->orders[r->chosen[diagonal ? a : 0]].delay);
  for (int d : r->delay) r->delay_seconds.push_back(d * data.median_step);
  const bool delayed = std::any_of(r->delay.begin(), r->delay.end(), [](int d) { return d > 0; });
  if (!diagonal) {
    m = r->orders[r->chosen[0]];
  } else {
    int nz = 0;
    for (int c : r->chosen) nz += r->orders[c].fit.A.rows();
    m.order = nz;
    m.ok = true;
    FitResult& f = m.fit;
    f.A = Eigen::MatrixXd::Zero(nz, nz);
    f.B = Eigen::MatrixXd::Zero(nz, data.m);
    f.C = Eigen::MatrixXd::Zero(data.p, nz);
    f.D = Eigen::MatrixXd::Zero(data.p, data.m);
    f.converged = true;
    f.status = FitStatus::kConverged;  // Unless an axis did not converge (below).
    int row = 0;
    for (int a = 0; a < axes; ++a) {
      const FitResult& fa = r->orders[r->chosen[a]].fit;
      const int n = static_cast<int>(fa.A.rows());
      f.A.block(row, row, n, n) = fa.A;
      f.B.block(row, a, n, 1) = fa.B;
      f.C.block(a, row, 1, n) = fa.C;
      f.D(a, a) = fa.D(0, 0);
      row += n;
      f.init_method = fa.init_method;
      f.initial_cost += fa.initial_cost;
      f.final_cost += fa.final_cost;
      f.iterations += fa.iterations;
      f.converged = f.converged && fa.converged;
      f.residuals += fa.residuals;
      f.free_parameters += fa.free_parameters;
      f.seconds += fa.seconds;
      f.ceres_brief += (a ? "\n  " : "") + data.output_names[a] + ": " + fa.ceres_brief;
      if (!fa.converged) f.termination += data.output_names[a] + ": " + fa.termination + " ";
      if (!fa.converged) f.status = fa.status;
    }
    if (f.termination.empty()) f.termination = "every axis converged";
    m.delay = r->delay[0];
    m.eval = EvaluateModel(mc.name, f.A, f.B, f.C, delayed ? DelayedInputs(data, r->delay) : data,
                           mc.offset, mc.increments, f.D);
    Score(&m);
  }
  if (delayed) {
    AppendInputDelays(m.fit.A, m.fit.B, m.fit.C, r->delay_seconds, mc.delay_pade_order, &r->A_out,
                      &r->B_out, &r->C_out, mc.feedthrough ? m.fit.D : Eigen::MatrixXd(),
                      &r->D_out);
  } else {
    r->A_out = m.fit.A;
    r->B_out = m.fit.B;
    r->C_out = m.fit.C;
    if (mc.feedthrough) r->D_out = m.fit.D;
  }
  VerifyOptions vo;
  vo.dc_gain_tolerance = config.dc_gain_tolerance;
  // Assumption 1 and the IOS bounds are about v = C z following v* of the same dimension.
  r->verified = data.m == data.p && !mc.feedthrough;
  if (r->verified) r->verify = VerifyLinearModel(r->A_out, r->B_out, r->C_out, vo);
  for (Comparison& c : r->compared) {
    c.eval = EvaluateModel(c.name, c.A, c.B, c.C, data, mc.offset, mc.increments);
    c.verify = VerifyLinearModel(c.A, c.B, c.C, vo);
  }
  // Warnings beside the written model.
  for (int a = 0; a < axes; ++a) {
    const OrderResult& o = r->orders[r->chosen[a]];
    const std::string axis = diagonal ? " for " + data.output_names[a] : "";
    if (!o.fit.converged) {
      r->warnings.push_back({config.config_file, 0, 0, "model.max_iterations",
                             "the selected fit" + axis + " (order " + std::to_string(o.order) +
                                 ") did not converge (" + ToString(o.fit.status) + ", cost " +
                                 F(o.fit.final_cost, 6) + "); the model is written and marked so",
                             true});
    }
    if (mc.order_max > mc.order_min && o.order == mc.order_max) {
      r->warnings.push_back({config.config_file, 0, 0, "model.order",
                             "the selected order" + axis + " (" + std::to_string(o.order) +
                                 ") is the largest offered; a wider range may select a larger one",
                             true});
    }
  }
  r->seconds_total = Seconds(t0);
  return IdentifyOutcome::kIdentified;
}

namespace {

// Rows of a fit table: model x (set, record) -> per channel fit / RMSE.
void FitTable(const IdentifyReport& r, bool velocity, std::ostringstream& os) {
  const Dataset& d = r.data;
  std::vector<const Evaluation*> evals = {&r.best().eval};
  for (const Comparison& c : r.compared) evals.push_back(&c.eval);
  // Units as configured (data.units); the quadrotor's m and m/s by default.
  const DataConfig& dc = r.config.data;
  const std::string out_unit =
      !dc.output_unit.empty() ? dc.output_unit : (d.position ? "m" : "m/s");
  const std::string unit = velocity && d.position
                               ? (dc.output_unit.empty() ? "m/s" : out_unit + "/" + dc.time_unit)
                               : out_unit;
  os << "  " << Pad("model", 16) << Pad("set", 12) << Pad("record", 12);
  for (int a = 0; a < d.p; ++a) os << LPad(d.output_names[a] + " fit %", 14);
  for (int a = 0; a < d.p; ++a) os << LPad("RMSE " + unit, 13);
  os << LPad("samples", 9) << "\n";
  for (int set = 0; set < 2; ++set) {
    if (d.Segments(set == 1) == 0) continue;
    for (const Evaluation* e : evals) {
      auto line = [&](const std::string& rec, const GroupFit& g) {
        os << "  " << Pad(e->model_name, 16) << Pad(set ? "validation" : "estimation", 12)
           << Pad(rec, 12);
        const auto& ch = velocity ? g.velocity : g.output;
        for (int a = 0; a < d.p; ++a) os << LPad(Fixed(ch[a].Fit(), 2), 14);
        for (int a = 0; a < d.p; ++a) os << LPad(F(ch[a].Rmse(), 4), 13);
        os << LPad(std::to_string(g.samples), 9) << "\n";
      };
      line("all", e->set[set]);
      if (e->record[set].size() > 1) {
        for (const auto& [rec, g] : e->record[set]) line(d.RecordName(rec), g);
      }
    }
  }
}

Json GroupJson(const GroupFit& g) {
  auto chans = [](const std::vector<ChannelStats>& v) {
    std::vector<double> fit, rmse;
    for (const ChannelStats& c : v) fit.push_back(c.Fit()), rmse.push_back(c.Rmse());
    return Json{{"fit_percent", fit}, {"rmse", rmse}};
  };
  return {{"samples", g.samples}, {"output", chans(g.output)}, {"velocity", chans(g.velocity)}};
}

Json EvalJson(const Evaluation& e, const Dataset& d) {
  Json j;
  j["model"] = e.model_name;
  for (int set = 0; set < 2; ++set) {
    Json& sj = j[set ? "validation" : "estimation"];
    sj["all"] = GroupJson(e.set[set]);
    Json& records = sj["records"] = Json::array();
    for (const auto& [rec, g] : e.record[set]) {
      records.push_back(
          {{"record", d.RecordName(rec)}, {"key", d.record_keys[rec]}, {"fit", GroupJson(g)}});
    }
  }
  return j;
}

}  // namespace

// "2 samples (0.1 s), Pade order 3 in the model file", per input if they differ.
std::string DelayText(const IdentifyReport& r) {
  std::ostringstream os;
  const bool same =
      std::all_of(r.delay.begin(), r.delay.end(), [&](int d) { return d == r.delay[0]; });
  for (int a = 0; a < (same ? 1 : r.data.m); ++a) {
    os << (a ? ", " : "") << (same ? "" : r.data.input_names[a] + " ") << r.delay[a] << " samples ("
       << F(r.delay_seconds[a]) << " s)";
  }
  os << ", Pade order " << r.config.model.delay_pade_order << " in the model file";
  return os.str();
}

std::string IdentifyText(const IdentifyReport& r) {
  std::ostringstream os;
  const Dataset& d = r.data;
  const IdentConfig& c = r.config;
  os << "data: " << d.file << "\n";
  os << "  inputs ";
  for (int a = 0; a < d.m; ++a) os << (a ? ", " : "") << d.input_names[a];
  os << "; outputs ";
  for (int a = 0; a < d.p; ++a) os << (a ? ", " : "") << d.output_names[a];
  os << " ("
     << (d.position ? "integrated outputs: the model includes the integrator y' = C z"
         : !c.data.output_unit.empty() ? "outputs y = C z"
                                       : "velocities")
     << ")\n";
  os << "  records: " << d.record_keys.size()
     << (d.record_column.empty() ? "" : " (by column " + d.record_column + ")") << "; median step "
     << F(d.median_step) << " s\n";
  os << "  estimation: " << d.Segments(false) << " segments, " << d.Samples(false)
     << " samples; validation: " << d.Segments(true) << " segments, " << d.Samples(true)
     << " samples\n";
  const SubspaceData& s = r.subspace;
  if (s.ok) {
    os << "subspace (PO-MOESP, " << s.horizon << " block rows, " << s.columns
       << " Hankel columns, step " << F(s.h) << " s) singular values:";
    for (int i = 0; i < std::min<int>(static_cast<int>(s.singular_values.size()), 16); ++i) {
      os << " " << F(s.singular_values[i], 3);
    }
    os << "\n";
  }
  os << "orders (fit % of "
     << (!c.data.output_unit.empty() ? (d.position ? "step-mean rate of the outputs" : "outputs")
         : d.position                ? "step-mean velocity"
                                     : "velocity")
     << ", mean over outputs; selection by " << ToString(c.model.selection) << "):\n";
  const bool delays = c.model.delay_max > 0;
  os << "  " << (c.model.structure == ModelConfig::Structure::kDiagonal ? Pad("axis", 10) : "")
     << (delays ? "delay  " : "")
     << "order   est fit %   val fit %         BIC         AIC  iterations  status            "
        "final cost  starts"
        "  time s\n";
  for (size_t i = 0; i < r.orders.size(); ++i) {
    const OrderResult& o = r.orders[i];
    const std::string axis = (o.axis >= 0 ? Pad(d.output_names[o.axis], 10) : "") +
                             (delays ? LPad(std::to_string(o.delay), 5) + "  " : "");
    if (!o.ok) {
      os << "  " << axis << LPad(std::to_string(o.order), 5) << "   not fitted: " << o.why << "\n";
      continue;
    }
    const bool selected =
        std::find(r.chosen.begin(), r.chosen.end(), static_cast<int>(i)) != r.chosen.end();
    os << "  " << axis << LPad(std::to_string(o.order), 5) << LPad(Fixed(o.est_fit, 3), 12)
       << LPad(Fixed(o.val_fit, 3), 12) << LPad(Fixed(o.bic, 1), 12) << LPad(Fixed(o.aic, 1), 12)
       << LPad(std::to_string(o.fit.iterations), 12) << "  " << Pad(ToString(o.fit.status), 16)
       << LPad(F(o.fit.final_cost, 8), 12) << LPad(std::to_string(o.fit.starts), 8)
       << LPad(Fixed(o.fit.seconds, 2), 8) << (selected ? "  <- selected" : "") << "\n";
  }
  const OrderResult& b = r.best();
  const bool at_top = c.model.order_max > c.model.order_min &&
                      std::any_of(r.chosen.begin(), r.chosen.end(),
                                  [&](int i) { return r.orders[i].order == c.model.order_max; });
  if (at_top) os << "  the selected order is the largest offered (" << c.model.order_max << ")\n";
  os << "model " << c.model.name << ": order " << b.order
     << (c.model.structure == ModelConfig::Structure::kDiagonal
             ? " (diagonal: one SISO model per axis)"
             : "")
     << ", initialised by " << b.fit.init_method
     << (c.model.unit_dc_gain ? ", constrained C A^-1 B = -I" : ", DC gain free")
     << (c.model.offset ? ", velocity offset per segment" : "")
     << (delays || c.model.delay_min > 0 ? ", input delay " + DelayText(r) : "")
     << (d.position ? (c.model.increments ? ", criterion: step-mean velocity error"
                                          : ", criterion: position error")
                    : "")
     << "\n";
  os << "ceres: " << ToString(b.fit.status) << "; " << b.fit.ceres_brief << "\n";
  for (size_t i = 0; i < b.fit.start_names.size(); ++i) {
    os << "  start " << i + 1 << ": " << b.fit.start_names[i] << ", cost "
       << (c.model.start_iterations > 0
               ? "after " + std::to_string(c.model.start_iterations) + " iterations "
               : "")
       << F(b.fit.start_costs[i], 8)
       << (b.fit.start_names[i] == b.fit.init_method ? "  <- used" : "") << "\n";
  }
  os << "  cost " << F(b.fit.initial_cost, 6) << " -> " << F(b.fit.final_cost, 6)
     << " (1/2 sum of squares, " << b.fit.residuals << " residuals, " << b.fit.free_parameters
     << " free parameters)\n";
  // Neutral labels when units are configured (general data), the quadrotor's otherwise.
  const bool neutral = !c.data.output_unit.empty();
  if (d.position) {
    os << (neutral ? "fit on the step-mean rate (y_k+1 - y_k) / h_k of the outputs, measured vs "
                     "simulated:\n"
                   : "fit on the step-mean velocity (p_k+1 - p_k) / h_k, measured vs simulated:\n");
    FitTable(r, true, os);
    os << (neutral ? "fit on the measured outputs:\n" : "fit on the measured positions:\n");
    FitTable(r, false, os);
  } else {
    os << (neutral ? "fit on the measured outputs:\n" : "fit on the measured velocities:\n");
    FitTable(r, true, os);
  }
  if (r.verified) {
    os << "verification of " << c.model.name << ":\n" << VerifyText(r.verify, "  ");
  } else {
    os << "verification of " << c.model.name << ": not applicable (" << d.p << " outputs, " << d.m
       << " inputs" << (c.model.feedthrough ? ", feedthrough D" : "")
       << "; Assumption 1 is about v = C z following v* of the same dimension)\n";
  }
  for (const Comparison& cm : r.compared) {
    os << "verification of " << cm.name << " (" << cm.file << "): Assumption 1 "
       << (cm.verify.passes() ? "holds" : "FAILS")
       << ", |I + C A^-1 B| = " << F(cm.verify.dc_residual) << ", peak-to-peak "
       << F(cm.verify.peak_to_peak.value) << " s, H-inf " << F(cm.verify.hinf.value) << " s\n";
  }
  os << "time: " << Fixed(r.seconds_total, 2) << " s (data " << Fixed(r.seconds_load, 2) << " s)\n";
  return os.str();
}

std::string IdentifyJson(const IdentifyReport& r) {
  const Dataset& d = r.data;
  const OrderResult& b = r.best();
  Json j;
  j["config"] = r.config.config_file;
  j["data"] = {{"file", d.file},
               {"position", d.position},
               {"records", d.record_keys.size()},
               {"median_step", d.median_step},
               {"estimation_segments", d.Segments(false)},
               {"estimation_samples", d.Samples(false)},
               {"validation_segments", d.Segments(true)},
               {"validation_samples", d.Samples(true)}};
  Json& warnings = j["warnings"] = Json::array();
  for (const LoadMessage& w : r.warnings) warnings.push_back(w.ToString());
  const Eigen::VectorXd& sv = r.subspace.singular_values;
  j["subspace"] = {{"ok", r.subspace.ok},
                   {"horizon", r.subspace.horizon},
                   {"singular_values", std::vector<double>(sv.data(), sv.data() + sv.size())}};
  Json& orders = j["orders"] = Json::array();
  for (const OrderResult& o : r.orders) {
    Json& oj = orders.emplace_back();
    oj["order"] = o.order;
    oj["axis"] = o.axis;
    oj["delay"] = o.delay;
    oj["ok"] = o.ok;
    if (o.ok) {
      oj["estimation_fit"] = o.est_fit;
      oj["validation_fit"] = o.val_fit;
      oj["bic"] = o.bic;
      oj["aic"] = o.aic;
      oj["iterations"] = o.fit.iterations;
      oj["converged"] = o.fit.converged;
      oj["status"] = ToString(o.fit.status);
      oj["final_cost"] = o.fit.final_cost;
      oj["starts"] = o.fit.starts;
      oj["init"] = o.fit.init_method;
      oj["seconds"] = o.fit.seconds;
    } else {
      oj["why"] = o.why;
    }
  }
  const bool at_top = r.config.model.order_max > r.config.model.order_min &&
                      std::any_of(r.chosen.begin(), r.chosen.end(), [&](int i) {
                        return r.orders[i].order == r.config.model.order_max;
                      });
  j["selected_order"] = b.order;
  j["selected_largest_offered"] = at_top;
  j["structure"] = ToString(r.config.model.structure);
  j["selection"] = ToString(r.config.model.selection);
  Json& model = j["model"];
  model["name"] = r.config.model.name;
  model["A"] = JsonMatrix(r.A_out);
  model["B"] = JsonMatrix(r.B_out);
  model["C"] = JsonMatrix(r.C_out);
  model["delay_samples"] = r.delay;
  model["delay_seconds"] = r.delay_seconds;
  model["delay_states"] = r.A_out.rows() - b.fit.A.rows();
  if (r.D_out.size() > 0) model["D"] = JsonMatrix(r.D_out);
  model["unit_dc_gain"] = r.config.model.unit_dc_gain;
  model["init"] = b.fit.init_method;
  j["ceres"] = {{"brief", b.fit.ceres_brief},
                {"termination", b.fit.termination},
                {"status", ToString(b.fit.status)},
                {"converged", b.fit.converged},
                {"iterations", b.fit.iterations},
                {"initial_cost", b.fit.initial_cost},
                {"final_cost", b.fit.final_cost},
                {"residuals", b.fit.residuals},
                {"free_parameters", b.fit.free_parameters}};
  Json& fit = j["fit"] = Json::array({EvalJson(b.eval, d)});
  for (const Comparison& c : r.compared) fit.push_back(EvalJson(c.eval, d));
  j["verification"] = r.verified ? VerifyReportJson(r.verify) : Json(nullptr);
  Json& compared = j["compared"] = Json::array();
  for (const Comparison& c : r.compared) {
    compared.push_back(
        {{"name", c.name}, {"file", c.file}, {"verification", VerifyReportJson(c.verify)}});
  }
  j["seconds"] = r.seconds_total;
  j["seconds_load"] = r.seconds_load;
  return DumpJson(j);
}

bool WriteIdentifyH5(const std::string& path, const IdentifyReport& r, std::string* error) {
  H5Writer w(path);
  const Dataset& d = r.data;
  const OrderResult& b = r.best();
  // Units as configured (data.units); the quadrotor's m/s and m by default.
  // The model's states are taken as dimensionless (as z in traces): A in 1/s,
  // B in 1/(s u), C in the unit of v = C z (the outputs', or their rate for
  // position outputs).
  const DataConfig& dc = r.config.data;
  const std::string in_unit = dc.input_unit.empty() ? "m/s" : dc.input_unit;
  const std::string out_unit =
      !dc.output_unit.empty() ? dc.output_unit : (d.position ? "m" : "m/s");
  const std::string v_unit = !d.position              ? out_unit
                             : dc.output_unit.empty() ? "m/s"
                                                      : out_unit + "/" + dc.time_unit;
  auto mat = [&](const std::string& name, const Eigen::MatrixXd& m, const std::string& units) {
    std::vector<double> v(m.size());
    for (int i = 0; i < m.rows(); ++i) {
      for (int j = 0; j < m.cols(); ++j) v[i * m.cols() + j] = m(i, j);
    }
    w.Write(name, {static_cast<std::uint64_t>(m.rows()), static_cast<std::uint64_t>(m.cols())},
            v.data());
    w.Units(name, units);
  };
  w.Attr("/", "config", r.config.config_file);
  w.Attr("/", "data", d.file);
  w.Attr("/", "position", static_cast<std::int64_t>(d.position));
  w.Attr("/", "inputs", d.input_names);
  w.Attr("/", "outputs", d.output_names);
  w.Attr("/", "record_column", d.record_column);
  w.Attr("/", "selected_order", static_cast<std::int64_t>(b.order));
  // Dataset names y_<model>: '/' and '.' would be paths, so they become '_'.
  auto dataset_name = [](std::string n) {
    for (char& ch : n) {
      if (ch == '/' || ch == '.' || ch == ' ') ch = '_';
    }
    return n;
  };
  std::vector<std::string> models = {dataset_name(r.config.model.name)};
  for (const Comparison& c : r.compared) models.push_back(dataset_name(c.name));
  w.Attr("/", "models", models);
  w.Group("/model");
  mat("/model/A", r.A_out, "1/" + dc.time_unit);
  mat("/model/B", r.B_out, "1/(" + dc.time_unit + " " + in_unit + ")");
  mat("/model/C", r.C_out, v_unit);
  w.Write("/model/delay_samples", {r.delay.size()},
          std::vector<double>(r.delay.begin(), r.delay.end()).data());
  w.Units("/model/delay_samples", "1");
  w.Group("/segments");
  for (size_t i = 0; i < d.segments.size(); ++i) {
    const Segment& s = d.segments[i];
    const std::string g = "/segments/" + std::to_string(i);
    w.Group(g);
    w.Attr(g, "set", std::string(s.validation ? "validation" : "estimation"));
    w.Attr(g, "record", d.RecordName(s.record));
    w.Attr(g, "record_key", d.record_keys[s.record]);
    w.Attr(g, "first_line", static_cast<std::int64_t>(s.first_line));
    w.Write(g + "/t", {static_cast<std::uint64_t>(s.samples())}, s.t.data());
    w.Units(g + "/t", dc.time_unit);
    mat(g + "/u", s.u, in_unit);
    mat(g + "/y", s.y, out_unit);
    mat(g + "/y_hat", b.eval.y_hat[i], out_unit);
    for (size_t c = 0; c < r.compared.size(); ++c)
      mat(g + "/y_" + models[c + 1], r.compared[c].eval.y_hat[i], out_unit);
  }
  w.Group("/orders");
  std::vector<double> ord, bic, est, val;
  for (const OrderResult& o : r.orders) {
    ord.push_back(o.order);
    bic.push_back(o.ok ? o.bic : NAN);
    est.push_back(o.ok ? o.est_fit : NAN);
    val.push_back(o.ok ? o.val_fit : NAN);
  }
  const std::uint64_t n = ord.size();
  w.Write("/orders/order", {n}, ord.data());
  w.Write("/orders/bic", {n}, bic.data());
  w.Write("/orders/estimation_fit", {n}, est.data());
  w.Write("/orders/validation_fit", {n}, val.data());
  w.Units("/orders/order", "1");
  w.Units("/orders/bic", "1");
  w.Units("/orders/estimation_fit", "%");
  w.Units("/orders/validation_fit", "%");
  w.Attr("/", "report_json", IdentifyJson(r));
  if (!w.Commit()) {
    *error = w.error();
    return false;
  }
  return true;
}

bool WriteIdentifiedModel(const std::string& path, const IdentifyReport& r, std::string* error) {
  const OrderResult& b = r.best();
  LinearModelFile m;
  m.name = r.config.model.name;
  m.description = r.config.model.description;
  m.A = r.A_out;
  m.B = r.B_out;
  m.C = r.C_out;
  m.D = r.D_out;
  std::ostringstream c;
  c << "Identified by `safeqp identify " << r.config.config_file << "` from " << r.data.file
    << "\n";
  c << "order " << b.order << " ("
    << (r.config.model.unit_dc_gain ? "C A^-1 B = -I enforced" : "DC gain free") << "); input v* (";
  for (int a = 0; a < r.data.m; ++a) c << (a ? ", " : "") << r.data.input_names[a];
  c << "), output v = C z\n";
  if (r.A_out.rows() > b.fit.A.rows()) {
    c << "input delay (samples x median step " << F(r.data.median_step) << " s):";
    for (int a = 0; a < r.data.m; ++a)
      c << " " << r.data.input_names[a] << " " << r.delay[a] << " (" << F(r.delay_seconds[a])
        << " s)";
    c << "; the first " << r.A_out.rows() - b.fit.A.rows() << " states are its order-"
      << r.config.model.delay_pade_order << " Pade approximant, the last " << b.order
      << " the identified model\n";
  }
  c << "fit % (" << (r.data.position ? "step-mean velocity" : "velocity")
    << ", mean over outputs): estimation " << Fixed(b.est_fit, 2) << ", validation "
    << Fixed(b.val_fit, 2) << "\n";
  c << "Ceres: "
    << (b.fit.converged ? "converged"
                        : "NOT converged: " + std::string(ToString(b.fit.status)) + " (" +
                              b.fit.termination + ")")
    << "\n";
  if (!r.verified) {
    c << "not an actuation model for scenarios (" << r.data.p << " outputs, " << r.data.m
      << " inputs" << (m.D.size() > 0 ? ", v = C z + D u" : "") << "); not verified";
    return WriteModelFile(path, m, c.str(), error);
  }
  c << "|I + C A^-1 B| = " << F(r.verify.dc_residual) << "; Assumption 1 "
    << (r.verify.passes() ? "holds" : "FAILS (set allow_unverified or dc_gain_tolerance to use it)")
    << "; stability margin " << F(r.verify.stability_margin) << " 1/s";
  return WriteModelFile(path, m, c.str(), error);
}

}  // namespace safeqp::ident
