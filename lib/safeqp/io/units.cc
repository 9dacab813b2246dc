#include "safeqp/io/units.h"

#include <cstring>

namespace safeqp {

namespace {

struct Entry {
  const char* key;
  const char* unit;
};

// Paths with the indices removed; a key matches a path that equals it or ends
// with "." + key (so "command.velocity" matches "agents.command.velocity").
constexpr Entry kFields[] = {
    {"safety.D", "m"},
    {"safety.D_s", "m"},
    {"safety.mu.k", "1/m"},
    {"safety.alpha_V", "(m/s) m"},
    {"safety.alpha_V.c", "(m/s) m"},
    {"safety.alpha_V.c3", "(m/s) m^3"},
    {"obstacles.position", "m"},
    {"agents.position", "m"},
    {"agents.initial_velocity", "m/s"},
    {"command.velocity", "m/s"},
    {"command.gain", "1/s"},
    {"command.goal", "m"},
    {"command.vmax", "m/s"},
    {"command.tolerance", "m"},
    {"reference.center", "m"},
    {"reference.amplitude", "m"},
    {"reference.phase", "rad"},
    {"reference.period", "s"},
    {"reference.radius", "m"},
    {"reference.points.t", "s"},
    {"reference.points.position", "m"},
    {"actuation.A", "1/s"},
    {"actuation.tau", "s"},
    {"actuation.vmax", "m/s"},
    {"actuation.amax", "m/s^2"},
    {"simulation.dt", "s"},
    {"simulation.dt_control", "s"},
    {"simulation.duration", "s"},
    {"simulation.record_every", "steps"},
    {"simulation.culling.near_radius", "m"},
    {"simulation.deadlock_breaking.angle", "rad"},
    {"simulation.deadlock_breaking.after", "s"},
    {"simulation.deadlock_breaking.hold", "s"},
    {"simulation.deadlock_breaking.range", "m"},
    {"braking.ramp", "s"},
    {"braking.margin", "m/s"},
    {"map.x", "m"},
    {"map.y", "m"},
    {"map.feasible_sets_at", "m"},
    {"map.feasible_box", "m/s"},
};

constexpr Entry kMetrics[] = {
    {"end_time", "s"},
    {"dt", "s"},
    {"dt_control", "s"},
    {"min_distance", "m"},
    {"min_distance_time", "s"},
    {"first_collision_time", "s"},
    {"max_vstar_rate", "m/s^2"},
    {"max_tracking_error", "m/s"},
    {"mean_command_deviation", "m/s"},
    {"agent_max_vstar_rate", "m/s^2"},
    {"vstar_rate_peak_time", "s"},
    {"final_position", "m"},
    {"vstar_total_variation", "m/s"},
    {"braking_times", "s"},
    {"stall_time", "s"},
    {"time_to_goal", "s"},
    {"deadlock_start", "s"},
    {"deadlock_time", "s"},
};

bool EndsWithKey(const std::string& path, const char* key) {
  const std::size_t n = std::strlen(key);
  if (path.size() < n || path.compare(path.size() - n, n, key) != 0) return false;
  return path.size() == n || path[path.size() - n - 1] == '.';
}

}  // namespace

std::string FieldUnit(const std::string& path) {
  std::string bare;  // The path without its [k] indices.
  int depth = 0;
  for (char c : path) {
    if (c == '[') {
      ++depth;
    } else if (c == ']') {
      depth = depth > 0 ? depth - 1 : 0;
    } else if (depth == 0) {
      bare += c;
    }
  }
  for (const Entry& e : kFields) {
    if (EndsWithKey(bare, e.key)) return e.unit;
  }
  return "";
}

std::string MetricUnit(const std::string& name, bool* boolean) {
  if (boolean != nullptr) *boolean = name == "collision";
  for (const Entry& e : kMetrics) {
    if (name == e.key) return e.unit;
  }
  return "";
}

}  // namespace safeqp
