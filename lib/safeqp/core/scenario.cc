#include "safeqp/core/scenario.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <utility>

namespace safeqp {

namespace {

void CheckVector(const Eigen::VectorXd& v, int dim, const std::string& path, Problems* out) {
  if (v.size() != dim) {
    out->push_back({path, "must have " + std::to_string(dim) +
                              " entries (the scenario dimension); got " +
                              std::to_string(v.size())});
  } else if (!v.allFinite()) {
    out->push_back({path, "entries must be finite numbers (found NaN or Inf)"});
  }
}

/// A finite vector's entries against a documented bound (kMaxCoordinate, kMaxSpeed).
void CheckBound(const Eigen::VectorXd& v, double bound, const char* unit, const std::string& path,
                Problems* out) {
  if (!v.allFinite() || v.size() == 0 || v.cwiseAbs().maxCoeff() <= bound) return;
  std::ostringstream os;
  os << "entries must lie within +-" << bound << " " << unit << " (got " << v.cwiseAbs().maxCoeff()
     << ")";
  out->push_back({path, os.str()});
}

/// Every pair (a, b), a < b, of `p` (positions of `dim` <= 3 finite entries)
/// closer than `reach` > 0, with possibly some farther ones, in lexicographic
/// order: the pairs the all-pairs loop would visit that can matter, in its
/// order. Points are sorted by cells of side 2 reach, so a pair closer than
/// reach lies in the same or adjacent cells whatever the rounding of x / side;
/// O(n log n + candidates). Coordinates too large for exact cell indices
/// (|x| / side > 2^50) fall back to every pair.
std::vector<std::pair<std::size_t, std::size_t>> CandidatePairs(
    const std::vector<const Eigen::VectorXd*>& p, int dim, double reach) {
  const std::size_t n = p.size();
  std::vector<std::pair<std::size_t, std::size_t>> out;
  const double side = 2 * reach;
  using Cell = std::array<std::int64_t, 3>;
  std::vector<std::pair<Cell, std::size_t>> cells(n);
  bool huge = !(side > 0) || !std::isfinite(side);
  for (std::size_t i = 0; i < n && !huge; ++i) {
    Cell c = {0, 0, 0};
    for (int a = 0; a < dim; ++a) {
      const double q = std::floor((*p[i])[a] / side);
      if (!(std::fabs(q) <= 0x1p50)) {
        huge = true;  // Not converted: beyond the int64 range the cast is undefined.
        break;
      }
      c[a] = static_cast<std::int64_t>(q);
    }
    cells[i] = {c, i};
  }
  if (huge) {
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = a + 1; b < n; ++b) out.emplace_back(a, b);
    }
    return out;
  }
  std::sort(cells.begin(), cells.end());
  const int span[3] = {1, dim > 1 ? 1 : 0, dim > 2 ? 1 : 0};
  for (std::size_t i = 0; i < n; ++i) {
    const Cell& c = cells[i].first;
    const std::size_t a = cells[i].second;
    for (int d0 = -span[0]; d0 <= span[0]; ++d0) {
      for (int d1 = -span[1]; d1 <= span[1]; ++d1) {
        for (int d2 = -span[2]; d2 <= span[2]; ++d2) {
          const Cell key = {c[0] + d0, c[1] + d1, c[2] + d2};
          auto it = std::lower_bound(
              cells.begin(), cells.end(), key,
              [](const std::pair<Cell, std::size_t>& e, const Cell& k) { return e.first < k; });
          for (; it != cells.end() && it->first == key; ++it) {
            if (it->second > a) out.emplace_back(a, it->second);
          }
        }
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

const EnumNames<TraceField>& TraceFieldNames() {
  using F = TraceField;
  static const EnumNames<F> names = {
      {"p", F::kP},           {"v", F::kV}, {"v_star", F::kVStar},
      {"v_c", F::kVC},        {"d", F::kD}, {"status", F::kStatus},
      {"active", F::kActive}, {"z", F::kZ}, {"min_distance", F::kMinDistance}};
  return names;
}

const char* ToString(TraceField f) { return EnumToString(TraceFieldNames(), f); }

Problems Scenario::Validate() const {
  Problems out;
  if (dimension != 2 && dimension != 3) {
    out.push_back({"dimension", "must be 2 or 3 (got " + std::to_string(dimension) + ")"});
    return out;
  }
  Problems sp = safety.Validate();
  PrefixPaths("safety", &sp);
  out.insert(out.end(), sp.begin(), sp.end());
  if (agents.empty()) out.push_back({"agents", "needs at least one agent"});
  if (agents.size() > kMaxAgents) {
    // Refused before the per-agent checks: the pair checks alone are O(N log N) but
    // a simulation step would evaluate up to N (N - 1) neighbour rows.
    std::ostringstream os;
    const double n = static_cast<double>(agents.size());
    os << "has " << agents.size() << " agents, more than the limit of " << kMaxAgents
       << " (each control update would solve " << agents.size() << " QPs over up to " << n * (n - 1)
       << " neighbour rows, about " << n * (n - 1) * 8 * dimension / 1e9
       << " GB of positions per step";
    // Control updates as the simulator counts steps (SimulationConfig::Steps).
    const double steps = std::round(simulation.duration / simulation.dt_control);
    if (std::isfinite(steps) && steps > 0.0) {
      // Time at the rate measured near the limit (kApproxAgentStepCpuSeconds).
      os << "; " << ApproxCpuTime(n * steps * kApproxAgentStepCpuSeconds) << " per filter for its "
         << ProblemNumber(steps)
         << " control updates at about 5e4 agent-steps per CPU-second, the rate measured at "
            "8192 agents in bench/README.md";
    }
    os << ")";
    out.push_back({"agents", os.str()});
    return out;
  }
  struct Point {
    std::string path;
    const Eigen::VectorXd* p;
  };
  std::vector<Point> points;
  for (size_t i = 0; i < agents.size(); ++i) {
    const std::string base = "agents[" + std::to_string(i) + "]";
    const size_t before = out.size();
    CheckVector(agents[i].position, dimension, base + ".position", &out);
    if (out.size() == before) points.push_back({base + ".position", &agents[i].position});
    CheckBound(agents[i].position, kMaxCoordinate, "m", base + ".position", &out);
    const CommandSpec& c = agents[i].command;
    if (c.velocity.size() == dimension) {
      CheckBound(c.velocity, kMaxSpeed, "m/s", base + ".command.velocity", &out);
    }
    if (c.goal.size() == dimension) {
      CheckBound(c.goal, kMaxCoordinate, "m", base + ".command.goal", &out);
    }
    if (std::isfinite(c.vmax) && std::abs(c.vmax) > kMaxSpeed) {
      out.push_back({base + ".command.vmax",
                     "must be at most " + std::to_string(static_cast<int>(kMaxSpeed)) + " m/s"});
    }
    Problems cp = agents[i].command.Validate(dimension);
    PrefixPaths(base + ".command", &cp);
    out.insert(out.end(), cp.begin(), cp.end());
    Problems ap = agents[i].actuation.Validate(dimension);
    const std::string& model = agents[i].actuation.model_file;
    for (Problem& p : ap) {
      if (!model.empty() && (p.path == "A" || p.path == "B" || p.path == "C")) {
        p.message = "(model file " + model + ") " + p.message;
      }
    }
    PrefixPaths(base + ".actuation", &ap);
    out.insert(out.end(), ap.begin(), ap.end());
    if (agents[i].initial_velocity.size() > 0) {
      CheckVector(agents[i].initial_velocity, dimension, base + ".initial_velocity", &out);
      CheckBound(agents[i].initial_velocity, kMaxSpeed, "m/s", base + ".initial_velocity", &out);
    }
  }
  Problems sim = simulation.Validate();
  Problems cull = simulation.culling.Validate(safety.D_s);
  PrefixPaths("culling", &cull);
  sim.insert(sim.end(), cull.begin(), cull.end());
  PrefixPaths("simulation", &sim);
  out.insert(out.end(), sim.begin(), sim.end());
  for (size_t i = 0; i < obstacles.size(); ++i) {
    const std::string base = "obstacles[" + std::to_string(i) + "]";
    const size_t before = out.size();
    CheckVector(obstacles[i].position, dimension, base + ".position", &out);
    if (out.size() == before) points.push_back({base + ".position", &obstacles[i].position});
    CheckBound(obstacles[i].position, kMaxCoordinate, "m", base + ".position", &out);
  }
  // Coinciding positions, and agents closer than D, over every pair (in the
  // order of a loop over a < b) but examining only pairs of nearby cells.
  std::vector<const Eigen::VectorXd*> where;
  for (const Point& q : points) where.push_back(q.p);
  const double reach =
      std::isfinite(safety.D) && safety.D > kSingularDistance ? safety.D : kSingularDistance;
  for (const auto& [a, b] : CandidatePairs(where, dimension, reach)) {
    const double dist = (*points[a].p - *points[b].p).norm();
    const bool both_obstacles = points[a].path.rfind("obstacles", 0) == 0;
    if (dist <= kSingularDistance) {
      out.push_back(
          {points[b].path, "coincides with " + points[a].path + " (two positions must differ)"});
    } else if (!both_obstacles && std::isfinite(safety.D) && dist < safety.D) {
      std::ostringstream os;
      os << "is " << dist << " m from " << points[a].path
         << ", inside the safety distance D = " << safety.D
         << " (agents must start at least D from every agent and obstacle)";
      out.push_back({points[b].path, os.str()});
    }
  }
  if (filters.empty()) out.push_back({"filters", "needs at least one filter"});
  for (size_t i = 0; i < filters.size(); ++i) {
    // The barrier is the scenario's safety, checked once above; the filter's
    // copy must not have drifted from it (a scenario edited in code).
    if (!filters[i].barrier.SameAs(safety)) {
      out.push_back({"filters[" + std::to_string(i) + "]",
                     "its barrier differs from the scenario's safety (a scenario's filters use "
                     "safety's values: FilterParams::barrier = Scenario::safety)"});
    }
    Problems own = filters[i].ValidateOwn(dimension);
    PrefixPaths("filters[" + std::to_string(i) + "]", &own);
    out.insert(out.end(), own.begin(), own.end());
    for (size_t j = 0; j < i; ++j) {
      if (filters[j].name == filters[i].name) {
        out.push_back({"filters[" + std::to_string(i) + "].name",
                       "duplicate filter name '" + filters[i].name + "'"});
      }
    }
  }
  for (size_t k = 0; k < output.agents.size(); ++k) {
    const int a = output.agents[k];
    const std::string path = "output.agents[" + std::to_string(k) + "]";
    if (a < 0 || a >= static_cast<int>(agents.size())) {
      out.push_back({path, "must index an agent: 0.." + std::to_string(agents.size() - 1) +
                               " (got " + std::to_string(a) + ")"});
    } else if (k > 0 && a <= output.agents[k - 1]) {
      out.push_back({path, "agent indices must be ascending and unique (got " + std::to_string(a) +
                               " after " + std::to_string(output.agents[k - 1]) + ")"});
    }
  }
  if (map.enabled) {
    if (dimension != 2) out.push_back({"map", "maps are 2-D only"});
    // With no agents, "agents" is already reported.
    if (!agents.empty() && (map.agent < 0 || map.agent >= static_cast<int>(agents.size()))) {
      out.push_back({"map.agent", "must index an agent: 0.." + std::to_string(agents.size() - 1) +
                                      " (got " + std::to_string(map.agent) + ")"});
    } else if (!agents.empty() && agents[map.agent].command.type != CommandSpec::Type::kConstant) {
      // The map holds v^c fixed while it moves the agent over the grid.
      out.push_back({"map.agent",
                     "the mapped agent needs a constant command (its v^c is held "
                     "fixed over the grid); agents[" +
                         std::to_string(map.agent) + "].command is " +
                         ToString(agents[map.agent].command.type)});
    }
    const GridSpec& g = map.grid;
    if (!(std::isfinite(g.x_min) && std::isfinite(g.x_max) && g.x_min < g.x_max)) {
      out.push_back({"map.x", "needs finite min < max"});
    }
    if (!(std::isfinite(g.y_min) && std::isfinite(g.y_max) && g.y_min < g.y_max)) {
      out.push_back({"map.y", "needs finite min < max"});
    }
    if (g.nx < 2 || g.nx > 4001) out.push_back({"map.x", "number of points must be in [2, 4001]"});
    if (g.ny < 2 || g.ny > 4001) out.push_back({"map.y", "number of points must be in [2, 4001]"});
    if (map.has_feasible_point &&
        !(std::isfinite(map.feasible_point[0]) && std::isfinite(map.feasible_point[1]))) {
      out.push_back({"map.feasible_sets_at", "entries must be finite numbers"});
    }
    if (!(std::isfinite(map.feasible_box) && map.feasible_box > 0)) {
      out.push_back({"map.feasible_box", "must be a finite number > 0"});
    }
  }
  return out;
}

std::vector<double> Scenario::NeighborsOf(int agent) const {
  std::vector<double> out;
  out.reserve((agents.size() + obstacles.size()) * dimension);
  for (size_t i = 0; i < agents.size(); ++i) {
    if (static_cast<int>(i) == agent) continue;
    for (int a = 0; a < dimension; ++a) out.push_back(agents[i].position[a]);
  }
  for (const ObstacleSpec& o : obstacles) {
    for (int a = 0; a < dimension; ++a) out.push_back(o.position[a]);
  }
  return out;
}

}  // namespace safeqp
