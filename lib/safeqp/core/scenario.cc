#include "safeqp/core/scenario.h"

#include <cmath>
#include <sstream>

namespace safeqp {

namespace {

void CheckVector(const Eigen::VectorXd& v, int dim, const std::string& path, Problems* out) {
  if (v.size() != dim) {
    out->push_back({path, "must have " + std::to_string(dim) + " entries (the scenario dimension); got " +
                              std::to_string(v.size())});
  } else if (!v.allFinite()) {
    out->push_back({path, "entries must be finite numbers (found NaN or Inf)"});
  }
}

}  // namespace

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
    }
  }
  Problems sim = simulation.Validate();
  PrefixPaths("simulation", &sim);
  out.insert(out.end(), sim.begin(), sim.end());
  for (size_t i = 0; i < obstacles.size(); ++i) {
    const std::string base = "obstacles[" + std::to_string(i) + "]";
    const size_t before = out.size();
    CheckVector(obstacles[i].position, dimension, base + ".position", &out);
    if (out.size() == before) points.push_back({base + ".position", &obstacles[i].position});
  }
  for (size_t a = 0; a < points.size(); ++a) {
    for (size_t b = a + 1; b < points.size(); ++b) {
      const double dist = (*points[a].p - *points[b].p).norm();
      const bool both_obstacles = points[a].path.rfind("obstacles", 0) == 0;
      if (dist <= kSingularDistance) {
        out.push_back({points[b].path, "coincides with " + points[a].path +
                                           " (two positions must differ)"});
      } else if (!both_obstacles && std::isfinite(safety.D) && dist < safety.D) {
        std::ostringstream os;
        os << "is " << dist << " m from " << points[a].path
           << ", inside the safety distance D = " << safety.D
           << " (agents must start at least D from every agent and obstacle)";
        out.push_back({points[b].path, os.str()});
      }
    }
  }
  if (filters.empty()) out.push_back({"filters", "needs at least one filter"});
  for (size_t i = 0; i < filters.size(); ++i) {
    Problems fp = filters[i].Validate(dimension);
    // Barrier problems are reported once, under safety.
    Problems own;
    for (Problem& p : fp) {
      if (p.path == "D" || p.path == "D_s" || p.path.rfind("mu", 0) == 0 ||
          p.path.rfind("alpha_V", 0) == 0) {
        continue;
      }
      own.push_back(p);
    }
    PrefixPaths("filters[" + std::to_string(i) + "]", &own);
    out.insert(out.end(), own.begin(), own.end());
    for (size_t j = 0; j < i; ++j) {
      if (filters[j].name == filters[i].name) {
        out.push_back({"filters[" + std::to_string(i) + "].name",
                       "duplicate filter name '" + filters[i].name + "'"});
      }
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
      out.push_back({"map.agent", "the mapped agent needs a constant command (its v^c is held "
                                  "fixed over the grid); agents[" + std::to_string(map.agent) +
                                  "].command is " + ToString(agents[map.agent].command.type)});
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
