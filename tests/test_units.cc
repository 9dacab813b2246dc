// Units of scenario fields and metrics (io/units.h) against the unit column of
// scenarios/README.md and the units RunSummary documents (core/simulator.h).
#include <catch2/catch.hpp>
#include <string>

#include "safeqp/io/units.h"

namespace safeqp {
namespace {

TEST_CASE("FieldUnit follows the scenario schema's unit column", "[units]") {
  // Vectors and their components share a unit; indices anywhere are ignored.
  CHECK(FieldUnit("agents[0].position") == "m");
  CHECK(FieldUnit("agents[12].position[1]") == "m");
  CHECK(FieldUnit("obstacles[2].position[0]") == "m");
  CHECK(FieldUnit("agents[0].initial_velocity") == "m/s");
  CHECK(FieldUnit("agents[0].command.velocity[0]") == "m/s");
  CHECK(FieldUnit("agents[1].command.gain") == "1/s");
  CHECK(FieldUnit("agents[1].command.goal") == "m");
  CHECK(FieldUnit("agents[1].command.vmax") == "m/s");
  CHECK(FieldUnit("agents[1].command.reference.period") == "s");
  CHECK(FieldUnit("agents[1].command.reference.phase[0]") == "rad");
  CHECK(FieldUnit("agents[1].command.reference.points[3].t") == "s");
  CHECK(FieldUnit("agents[1].command.reference.points[3].position") == "m");
  CHECK(FieldUnit("agents[0].actuation.tau[1]") == "s");
  CHECK(FieldUnit("agents[0].actuation.vmax") == "m/s");
  CHECK(FieldUnit("agents[0].actuation.amax") == "m/s^2");
  CHECK(FieldUnit("safety.D") == "m");
  CHECK(FieldUnit("safety.D_s") == "m");
  CHECK(FieldUnit("safety.mu.k") == "1/m");
  CHECK(FieldUnit("simulation.dt") == "s");
  CHECK(FieldUnit("simulation.dt_control") == "s");
  CHECK(FieldUnit("simulation.duration") == "s");
  CHECK(FieldUnit("simulation.culling.near_radius") == "m");
  // Dimensionless, or not a quantity.
  CHECK(FieldUnit("filters[1].c_P") == "");
  CHECK(FieldUnit("filters[1].basis.n_p") == "");
  CHECK(FieldUnit("filters[0].delta") == "");
  CHECK(FieldUnit("agents[0].actuation.uncertainty.time_scale_sigma") == "");
  CHECK(FieldUnit("agents[0].actuation.model") == "");
  CHECK(FieldUnit("simulation.seed") == "");
  CHECK(FieldUnit("") == "");
  // A key matches whole path components only.
  CHECK(FieldUnit("safety.D_sx") == "");
  CHECK(FieldUnit("xagents.position") == "");
}

TEST_CASE("MetricUnit follows RunSummary and flags booleans", "[units]") {
  bool boolean = true;
  CHECK(MetricUnit("min_distance", &boolean) == "m");
  CHECK_FALSE(boolean);
  CHECK(MetricUnit("max_vstar_rate") == "m/s^2");
  CHECK(MetricUnit("agent_max_vstar_rate") == "m/s^2");
  CHECK(MetricUnit("first_collision_time") == "s");
  CHECK(MetricUnit("max_tracking_error") == "m/s");
  CHECK(MetricUnit("final_position") == "m");
  CHECK(MetricUnit("braking_times") == "s");
  CHECK(MetricUnit("collision", &boolean) == "");
  CHECK(boolean);
  CHECK(MetricUnit("qp_evaluations", &boolean) == "");
  CHECK_FALSE(boolean);
}

}  // namespace
}  // namespace safeqp
