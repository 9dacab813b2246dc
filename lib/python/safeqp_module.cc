// The Python module `safeqp` (pybind11): scenarios, safety filters,
// simulation and model verification, numpy arrays in and out.
//
//   s = safeqp.load_scenario(path, set={"simulation.duration": 2})
//   f = s.filter("rprf")                       # or s.filters[k]
//   r = f.evaluate(p, neighbours, v_c)         # r.v_star, r.d, r.status, r.active
//   run = safeqp.simulate(s, f)                # run["p"] (T, A, n), run["metrics"]
//   report = safeqp.verify(model_path)         # `safeqp verify --json`'s object
//
// Every number is the one the CLI computes for the same input (same library
// calls). Bad input raises: safeqp.InputError (a ValueError) carrying the
// CLI's located messages ("file:line:column: path: message", one a line) for
// scenario and model files, ValueError for arrays of a wrong shape or with
// NaN/inf entries, TypeError for arrays that are not real numbers. Nothing
// reaches a C++ assertion or crashes the interpreter.
//
// Thread safety: a Filter is immutable and may be evaluated from several
// Python threads; simulate releases the GIL while it runs and stops on Ctrl-C
// (KeyboardInterrupt).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "safeqp/core/safety_filter.h"
#include "safeqp/core/scenario.h"
#include "safeqp/core/simulator.h"
#include "safeqp/core/thread_pool.h"
#include "safeqp/core/version.h"
#include "safeqp/io/scenario_loader.h"
#include "safeqp/io/trace_writer.h"
#ifdef SAFEQP_WITH_IDENT
#include "safeqp/ident/model_file.h"
#include "safeqp/ident/verify.h"
#endif

namespace py = pybind11;

namespace safeqp::python {

namespace {

/// Bad input file or parameter; safeqp.InputError (a ValueError) in Python.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string Join(const std::vector<LoadMessage>& messages) {
  std::string s;
  for (const LoadMessage& m : messages) s += (s.empty() ? "" : "\n") + m.ToString();
  return s;
}

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) {
    s += (k ? ", " : "") + std::to_string(a.shape(k));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

/// `obj` as a C-ordered float64 array of real numbers (ints are converted);
/// TypeError for anything else (complex, bool, strings, objects).
py::array_t<double> RealArray(const py::handle& obj, const std::string& what) {
  py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error(what + ": expected an array of real numbers");
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(what + ": expected real numbers (float64 or integer dtype), got dtype " +
                         std::string(py::str(a.dtype())));
  }
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
}

/// Entries of `a` (already shape-checked), ValueError at the first NaN/inf.
std::vector<double> FiniteValues(const py::array_t<double>& a, const std::string& what) {
  std::vector<double> v(a.data(), a.data() + a.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::isfinite(v[i])) continue;
    std::string index;
    if (a.ndim() == 2) {
      index = std::to_string(i / a.shape(1)) + ", " + std::to_string(i % a.shape(1));
    } else {
      index = std::to_string(i);
    }
    std::ostringstream os;
    os << v[i];
    throw py::value_error(what + "[" + index + "]: must be finite, got " + os.str());
  }
  return v;
}

/// A vector of `n` entries (shape (n,)).
std::vector<double> ReadVector(const py::handle& obj, int n, const std::string& what) {
  const py::array_t<double> a = RealArray(obj, what);
  if (a.ndim() != 1 || a.shape(0) != n) {
    throw py::value_error(what + ": expected shape (" + std::to_string(n) + ",), got " +
                          ShapeText(a));
  }
  return FiniteValues(a, what);
}

/// Rows of `n` entries (shape (m, n), m >= 0; any empty array is m = 0).
std::vector<double> ReadRows(const py::handle& obj, int n, const std::string& what) {
  const py::array_t<double> a = RealArray(obj, what);
  if (a.size() == 0) return {};
  if (a.ndim() != 2 || a.shape(1) != n) {
    throw py::value_error(what + ": expected shape (m, " + std::to_string(n) + "), got " +
                          ShapeText(a));
  }
  return FiniteValues(a, what);
}

py::array_t<double> ToArray(const std::vector<double>& v, std::vector<py::ssize_t> shape) {
  return py::array_t<double>(shape, v.data());
}

/// A Python value as YAML text for a --set override: str as written (YAML
/// syntax), bool, int, float (round-trip repr), sequences, dicts, arrays.
std::string YamlValue(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return std::string(py::str(v));
  if (py::isinstance<py::float_>(v)) {
    const double x = v.cast<double>();
    if (std::isnan(x)) return ".nan";
    if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
    return std::string(py::repr(v));
  }
  if (py::isinstance<py::array>(v)) return YamlValue(v.attr("tolist")(), key);
  if (py::isinstance<py::dict>(v)) {
    std::string s = "{";
    for (const auto& item : v.cast<py::dict>()) {
      s += (s.size() > 1 ? ", " : "") + std::string(py::str(item.first)) + ": " +
           YamlValue(item.second, key);
    }
    return s + "}";
  }
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string s = "[";
    for (const py::handle& e : v) s += (s.size() > 1 ? ", " : "") + YamlValue(e, key);
    return s + "]";
  }
  throw py::type_error("set[" + key + "]: cannot write a " +
                       std::string(py::str(v.get_type().attr("__name__"))) +
                       " as YAML (use str, bool, int, float, list, dict or a numpy array)");
}

/// `set` of load_scenario: None, {PATH: VALUE} or ["PATH=VALUE", ...].
std::vector<std::string> Overrides(const py::object& set) {
  std::vector<std::string> out;
  if (set.is_none()) return out;
  if (py::isinstance<py::dict>(set)) {
    for (const auto& item : set.cast<py::dict>()) {
      const std::string key = py::str(item.first);
      out.push_back(key + "=" + YamlValue(item.second, key));
    }
    return out;
  }
  if (py::isinstance<py::str>(set)) return {set.cast<std::string>()};
  for (const py::handle& e : set) {
    if (!py::isinstance<py::str>(e)) {
      throw py::type_error("set: expected a dict {PATH: VALUE} or strings \"PATH=VALUE\"");
    }
    out.push_back(e.cast<std::string>());
  }
  return out;
}

/// Result of Filter.evaluate.
struct Evaluation {
  py::array_t<double> v_star;
  double d = 0;
  std::string status;
  std::vector<int> active;
  std::vector<int> conflict;
  int iterations = 0;
  py::object singular_neighbor = py::none();
};

/// A filter of a scenario (shared, immutable).
class Filter {
 public:
  explicit Filter(std::shared_ptr<const SafetyFilter> f) : f_(std::move(f)) {}
  const SafetyFilter& get() const { return *f_; }

  Evaluation Evaluate(const py::handle& p, const py::handle& neighbours, const py::handle& v_c,
                      bool braked) const {
    const int n = f_->dim();
    const std::vector<double> pi = ReadVector(p, n, "p");
    const std::vector<double> nb = ReadRows(neighbours, n, "neighbours");
    const std::vector<double> vc = ReadVector(v_c, n, "v_c");
    const int m = static_cast<int>(nb.size()) / n;
    FilterWorkspace ws(m, static_cast<int>(f_->basis().rows.rows()));
    FilterState state;
    state.braked = braked;
    FilterResult r;
    f_->Evaluate(pi.data(), nb.data(), m, vc.data(), &state, &ws, &r);
    Evaluation e;
    e.v_star = ToArray(std::vector<double>(r.v_star.data(), r.v_star.data() + n), {n});
    e.d = r.d;
    e.status = ToString(r.status);
    e.active.assign(r.active.index.begin(), r.active.index.begin() + r.active.size);
    e.conflict.assign(r.conflict.index.begin(), r.conflict.index.begin() + r.conflict.size);
    e.iterations = r.iterations;
    if (r.singular_neighbor >= 0) e.singular_neighbor = py::int_(r.singular_neighbor);
    return e;
  }

 private:
  std::shared_ptr<const SafetyFilter> f_;
};

/// A loaded, validated scenario with its filters built.
struct LoadedScenario {
  Scenario s;
  std::vector<Filter> filters;
  std::vector<std::string> warnings;

  int CheckAgent(int agent) const {
    const int na = static_cast<int>(s.agents.size());
    if (agent < 0 || agent >= na) {
      throw py::index_error("agent: " + std::to_string(agent) + " is not in [0, " +
                            std::to_string(na) + ")");
    }
    return agent;
  }
  const Filter& FilterNamed(const std::string& name) const {
    std::string names;
    for (const Filter& f : filters) {
      if (f.get().params().name == name) return f;
      names += (names.empty() ? "" : ", ") + f.get().params().name;
    }
    throw py::key_error("filter: no filter named \"" + name + "\" in " + s.source_path +
                        " (filters: " + names + ")");
  }
};

std::shared_ptr<LoadedScenario> LoadScenario(const std::string& path, const py::object& set) {
  const std::vector<std::string> sets = Overrides(set);
  LoadResult r = LoadScenarioFile(path, sets);
  if (!r.ok()) throw InputError(Join(r.errors));
  auto out = std::make_shared<LoadedScenario>();
  out->s = std::move(r.scenario);
  for (const LoadMessage& w : r.warnings) out->warnings.push_back(w.ToString());
  for (const FilterParams& fp : out->s.filters) {
    std::shared_ptr<const SafetyFilter> f = SafetyFilter::Create(fp, out->s.dimension);
    if (!f) throw InputError(path + ": filter " + fp.name + " cannot be built");
    out->filters.emplace_back(std::move(f));
  }
  for (const std::string& w : out->warnings) {
    if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 1) != 0) throw py::error_already_set();
  }
  return out;
}

/// RunSummary metrics as a dict with the names of `run --json`.
class DictVisitor final : public MetricVisitor {
 public:
  explicit DictVisitor(int dim) : dim_(dim) {}
  py::dict out;
  void Scalar(const char* name, double value) override { out[name] = value; }
  void Integer(const char* name, long value) override { out[name] = value; }
  void Boolean(const char* name, bool value) override { out[name] = value; }
  void Text(const char* name, const std::string& value) override { out[name] = value; }
  void PerAgent(const char* name, const std::vector<double>& value) override {
    const auto size = static_cast<py::ssize_t>(value.size());
    // final_position holds dim values per agent: an (agents, dim) array.
    if (std::string(name) == "final_position") {
      out[name] = ToArray(value, {size / dim_, dim_});
    } else {
      out[name] = ToArray(value, {size});
    }
  }

 private:
  py::ssize_t dim_;
};

py::dict SimulateRun(const LoadedScenario& sc, const py::object& filter, int record_every,
                     int threads) {
  const Scenario& s = sc.s;
  const Filter* f = nullptr;
  if (py::isinstance<py::str>(filter)) {
    f = &sc.FilterNamed(filter.cast<std::string>());
  } else {
    if (!py::isinstance<Filter>(filter)) {
      throw py::type_error("filter: expected a Filter or a filter name");
    }
    f = filter.cast<const Filter*>();
    if (f->get().dim() != s.dimension) {
      throw py::value_error("filter: built for dimension " + std::to_string(f->get().dim()) +
                            ", the scenario has dimension " + std::to_string(s.dimension));
    }
  }
  if (threads < 1 || threads > kMaxThreads) {
    throw py::value_error("threads: must be an integer in [1, " + std::to_string(kMaxThreads) +
                          "], got " + std::to_string(threads));
  }
  if (record_every < 0) {
    throw py::value_error("record_every: must be >= 1 (or 0: as `safeqp run` chooses), got " +
                          std::to_string(record_every));
  }
  SimulationConfig config = s.simulation;
  // 0: the decimation `safeqp run` uses for one run.
  config.record_every = record_every > 0 ? record_every : ResolveRecordEvery(s, 1);
  const SimWorld world = s.BuildWorld();
  MemorySink sink;
  RunSummary summary;
  std::exception_ptr failure;
  bool interrupted = false;
  {
    // The run proceeds on a worker thread without the GIL while this thread
    // checks Python's signals: Ctrl-C stops the run and raises KeyboardInterrupt.
    py::gil_scoped_release release;
    ExecutionOptions exec;
    exec.threads = threads;
    std::atomic<bool> cancel{false};
    std::mutex mutex;
    std::condition_variable cv;
    bool done = false;
    std::thread worker([&] {
      try {
        summary = Simulate(world, f->get(), config, &sink, &cancel, exec);
      } catch (...) {  // std::bad_alloc of the in-memory trace: MemoryError in Python.
        failure = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mutex);
      done = true;
      cv.notify_one();
    });
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex);
        if (cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; })) break;
      }
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {
        interrupted = true;
        cancel.store(true);
        break;
      }
    }
    worker.join();
  }
  if (failure) std::rethrow_exception(failure);
  if (interrupted) throw py::error_already_set();  // Set by PyErr_CheckSignals.
  const auto frames = static_cast<py::ssize_t>(sink.t.size());
  const py::ssize_t na = sink.info.num_agents, n = sink.info.dim;
  py::dict out;
  out["name"] = summary.run_name;
  out["agents"] = sink.info.agent_names;
  out["record_every"] = config.record_every;
  out["t"] = ToArray(sink.t, {frames});
  out["p"] = ToArray(sink.p, {frames, na, n});
  out["v"] = ToArray(sink.v, {frames, na, n});
  out["v_star"] = ToArray(sink.v_star, {frames, na, n});
  out["v_c"] = ToArray(sink.v_c, {frames, na, n});
  out["d"] = ToArray(sink.d, {frames, na});
  out["status"] = py::array_t<std::int8_t>({frames, na}, sink.status.data());
  out["active"] = py::array_t<std::int32_t>({frames, na, static_cast<py::ssize_t>(kMaxQpVars)},
                                            sink.active.data());
  out["z"] = ToArray(sink.z, {frames, static_cast<py::ssize_t>(sink.info.total_state)});
  out["min_distance"] = ToArray(sink.min_distance, {frames});
  DictVisitor metrics(static_cast<int>(n));
  VisitMetrics(summary, &metrics);
  out["metrics"] = metrics.out;
  return out;
}

#ifdef SAFEQP_WITH_IDENT
py::dict VerifyModel(const std::string& model, double dc_tolerance, double xi_fraction) {
  if (!(dc_tolerance >= 0)) throw py::value_error("dc_tolerance: must be >= 0");
  if (!(xi_fraction >= 0 && xi_fraction < 1)) {
    throw py::value_error("xi_fraction: must be in [0, 1)");
  }
  ident::LinearModelFile m;
  std::vector<LoadMessage> errors;
  if (!ident::ReadModelFile(model, &m, &errors)) throw InputError(Join(errors));
  ident::VerifyOptions vo;
  vo.dc_gain_tolerance = dc_tolerance;
  vo.xi_fraction = xi_fraction;
  const ident::VerifyReport r = ident::VerifyLinearModel(m.A, m.B, m.C, vo);
  // The object of `safeqp verify --json`, read by Python's json module.
  py::dict out;
  out["model"] = model;
  out["name"] = m.name;
  out["verification"] = py::module_::import("json").attr("loads")(ident::VerifyJson(r));
  out["passes"] = r.passes();
  return out;
}
#endif

}  // namespace

}  // namespace safeqp::python

PYBIND11_MODULE(safeqp, m) {
  using namespace safeqp;          // NOLINT(build/namespaces)
  using namespace safeqp::python;  // NOLINT(build/namespaces)
  m.doc() = "QP safety filters (conventional, RP, RPRF) for multi-agent systems";
  m.attr("__version__") = kVersion;
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

  py::class_<Evaluation>(m, "Evaluation", "Result of Filter.evaluate")
      .def_readonly("v_star", &Evaluation::v_star, "Safe velocity v*, shape (n,), m/s")
      .def_readonly("d", &Evaluation::d, "d_i in [0, delta] (0 for the conventional filter)")
      .def_readonly("status", &Evaluation::status,
                    "ok | infeasible | braking | singular | solver_failure")
      .def_readonly("active", &Evaluation::active,
                    "Active QP rows (numbering of core/safety_filter.h: neighbours or A^r "
                    "rows first, then d_i >= 0 and d_i <= delta)")
      .def_readonly("conflict", &Evaluation::conflict,
                    "Infeasible conventional QP: the conflicting rows")
      .def_readonly("iterations", &Evaluation::iterations, "QP add/drop steps")
      .def_readonly("singular_neighbor", &Evaluation::singular_neighbor,
                    "Index of the neighbour p coincides with (status singular), else None")
      .def("__repr__", [](const Evaluation& e) {
        return "Evaluation(status=" + e.status + ", v_star=" + std::string(py::repr(e.v_star)) +
               ", d=" + std::string(py::repr(py::float_(e.d))) +
               ", active=" + std::string(py::repr(py::cast(e.active))) + ")";
      });

  py::class_<Filter>(m, "Filter", "One safety filter of a scenario (immutable)")
      .def_property_readonly("name", [](const Filter& f) { return f.get().params().name; })
      .def_property_readonly("type",
                             [](const Filter& f) { return ToString(f.get().params().type); })
      .def_property_readonly("dim", [](const Filter& f) { return f.get().dim(); })
      .def_property_readonly("delta", [](const Filter& f) { return f.get().params().delta; })
      .def_property_readonly(
          "basis",
          [](const Filter& f) {
            const Eigen::MatrixXd& A = f.get().basis().rows;
            std::vector<double> rows(f.get().rows_major(),
                                     f.get().rows_major() + A.rows() * A.cols());
            return ToArray(
                rows, {static_cast<py::ssize_t>(A.rows()), static_cast<py::ssize_t>(A.cols())});
          },
          "A^r, shape (n_p, n) (RPRF; (0, 0) otherwise)")
      .def("evaluate", &Filter::Evaluate, py::arg("p"), py::arg("neighbours"), py::arg("v_c"),
           py::arg("braked") = false,
           "v*, d_i, status and active rows for an agent at p (shape (n,)) with neighbours "
           "(shape (m, n); other agents and obstacles alike) and command v_c (shape (n,)). "
           "braked: the RPRF braking latch of an agent that has braked before.")
      .def("__repr__", [](const Filter& f) {
        return "Filter(name=" + f.get().params().name +
               ", type=" + ToString(f.get().params().type) + ")";
      });

  py::class_<LoadedScenario, std::shared_ptr<LoadedScenario>>(m, "Scenario",
                                                              "A loaded, validated scenario")
      .def_property_readonly("name", [](const LoadedScenario& l) { return l.s.name; })
      .def_property_readonly("description", [](const LoadedScenario& l) { return l.s.description; })
      .def_property_readonly("path", [](const LoadedScenario& l) { return l.s.source_path; })
      .def_property_readonly("text", [](const LoadedScenario& l) { return l.s.text; })
      .def_property_readonly("dimension", [](const LoadedScenario& l) { return l.s.dimension; })
      .def_property_readonly("D", [](const LoadedScenario& l) { return l.s.safety.D; })
      .def_property_readonly("dt", [](const LoadedScenario& l) { return l.s.simulation.dt; })
      .def_property_readonly("duration",
                             [](const LoadedScenario& l) { return l.s.simulation.duration; })
      .def_readonly("warnings", &LoadedScenario::warnings)
      .def_readonly("filters", &LoadedScenario::filters)
      .def_property_readonly("agents",
                             [](const LoadedScenario& l) {
                               std::vector<std::string> names;
                               for (const AgentSpec& a : l.s.agents) names.push_back(a.name);
                               return names;
                             })
      .def_property_readonly("obstacle_names",
                             [](const LoadedScenario& l) {
                               std::vector<std::string> names;
                               for (const ObstacleSpec& o : l.s.obstacles) names.push_back(o.name);
                               return names;
                             })
      .def_property_readonly(
          "positions",
          [](const LoadedScenario& l) {
            const int n = l.s.dimension;
            std::vector<double> p;
            for (const AgentSpec& a : l.s.agents)
              p.insert(p.end(), a.position.data(), a.position.data() + n);
            return ToArray(p, {static_cast<py::ssize_t>(l.s.agents.size()), n});
          },
          "Initial agent positions, shape (agents, n), m")
      .def_property_readonly(
          "obstacles",
          [](const LoadedScenario& l) {
            const int n = l.s.dimension;
            std::vector<double> p;
            for (const ObstacleSpec& o : l.s.obstacles)
              p.insert(p.end(), o.position.data(), o.position.data() + n);
            return ToArray(p, {static_cast<py::ssize_t>(l.s.obstacles.size()), n});
          },
          "Obstacle positions, shape (obstacles, n), m")
      .def(
          "neighbours",
          [](const LoadedScenario& l, int agent) {
            const std::vector<double> nb = l.s.NeighborsOf(l.CheckAgent(agent));
            const int n = l.s.dimension;
            return ToArray(nb, {static_cast<py::ssize_t>(nb.size()) / n, n});
          },
          py::arg("agent"),
          "Neighbours of an agent at the initial positions in QP row order (the other agents, "
          "then the obstacles), shape (m, n)")
      .def(
          "command",
          [](const LoadedScenario& l, int agent, double t, const py::object& p) {
            const AgentSpec& a = l.s.agents[l.CheckAgent(agent)];
            const int n = l.s.dimension;
            std::vector<double> pos(a.position.data(), a.position.data() + n);
            if (!p.is_none()) pos = ReadVector(p, n, "p");
            if (!std::isfinite(t)) throw py::value_error("t: must be finite");
            std::vector<double> v(n);
            a.command.Evaluate(t, pos.data(), v.data());
            return ToArray(v, {n});
          },
          py::arg("agent"), py::arg("t") = 0.0, py::arg("p") = py::none(),
          "The agent's command v^c at time t and position p (default: its initial one)")
      .def("filter", &LoadedScenario::FilterNamed, py::arg("name"),
           py::return_value_policy::reference_internal, "The filter with this name")
      .def("__repr__", [](const LoadedScenario& l) {
        return "Scenario(name=" + l.s.name + ", agents=" + std::to_string(l.s.agents.size()) +
               ", filters=" + std::to_string(l.filters.size()) + ")";
      });

  m.def("load_scenario", &LoadScenario, py::arg("path"), py::arg("set") = py::none(),
        "Loads and validates a scenario YAML file. set: overrides as `safeqp run --set` "
        "takes them, a dict {PATH: VALUE} (VALUE a Python value or YAML text) or a list of "
        "\"PATH=VALUE\" strings. Raises InputError with the CLI's located messages.");
  m.def("simulate", &SimulateRun, py::arg("scenario"), py::arg("filter"),
        py::arg("record_every") = 0, py::arg("threads") = 1,
        "Simulates the scenario with one filter (a Filter or a filter name) as `safeqp run` "
        "does. Returns a dict: t (T,), p, v, v_star, v_c (T, A, n), d, status (T, A), active "
        "(T, A, 4), z (T, Z), min_distance (T,), agents, name, record_every, and metrics (the "
        "dict of `run --json`; per-agent metrics as arrays, final_position (A, n)). "
        "record_every 0 chooses as `safeqp run` does. Results do not depend on threads.");
#ifdef SAFEQP_WITH_IDENT
  m.def("verify", &VerifyModel, py::arg("model"), py::arg("dc_tolerance") = 5e-3,
        py::arg("xi_fraction") = 0.5,
        "Checks a linear actuation model file against Assumption 1 as `safeqp verify --json` "
        "does: returns its object (model, name, verification) and passes (bool).");
#endif
}
