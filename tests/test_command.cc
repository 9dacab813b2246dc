// Primary controllers (core/command.h): every reference and command against its
// closed form or a finite difference, and the Sec. VI-C references of SPEC
// section 5 as loaded from scenarios/paper/sec6c.yaml.
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "safeqp/core/command.h"
#include "safeqp/io/scenario_loader.h"

namespace {

using Eigen::VectorXd;
using safeqp::CommandSpec;
using safeqp::Problems;

constexpr double kPi = 3.14159265358979323846;

VectorXd V2(double x, double y) { return (VectorXd(2) << x, y).finished(); }

bool HasPath(const Problems& ps, const std::string& path, const std::string& fragment = "") {
  for (const auto& p : ps) {
    if (p.path == path && p.message.find(fragment) != std::string::npos) return true;
  }
  return false;
}

std::string Dump(const Problems& ps) {
  std::string s;
  for (const auto& p : ps) s += p.path + ": " + p.message + "\n";
  return s;
}

CommandSpec Sinusoid(const VectorXd& center, const VectorXd& amplitude, const VectorXd& phase,
                     double period, double gain) {
  CommandSpec c;
  c.type = CommandSpec::Type::kTracking;
  c.reference = CommandSpec::Reference::kSinusoid;
  c.center = center;
  c.amplitude = amplitude;
  c.phase = phase;
  c.period = period;
  c.gain = gain;
  return c;
}

CommandSpec Circle(const VectorXd& center, double radius, double period, double phase) {
  CommandSpec c;
  c.type = CommandSpec::Type::kTracking;
  c.reference = CommandSpec::Reference::kCircle;
  c.center = center;
  c.radius = radius;
  c.period = period;
  c.circle_phase = phase;
  c.gain = 2.0;
  return c;
}

CommandSpec Waypoints() {
  CommandSpec c;
  c.type = CommandSpec::Type::kTracking;
  c.reference = CommandSpec::Reference::kWaypoints;
  c.gain = 1.5;
  c.waypoint_times = {1.0, 3.0, 4.0};
  c.waypoints = {V2(0.0, 0.0), V2(2.0, -1.0), V2(2.0, 1.0)};
  return c;
}

CommandSpec GotoGoal(const VectorXd& goal, double gain, double vmax, double tol) {
  CommandSpec c;
  c.type = CommandSpec::Type::kGotoGoal;
  c.goal = goal;
  c.gain = gain;
  c.vmax = vmax;
  c.tolerance = tol;
  return c;
}

// dp^r/dt vs the central difference (p^r(t+h) - p^r(t-h)) / 2h, error O(h^2).
void CheckDerivativeByFiniteDifference(const CommandSpec& c, int dim, double t0, double t1) {
  const double h = 1e-5;
  std::vector<double> pr(dim), dpr(dim), pp(dim), pm(dim), tmp(dim);
  for (double t = t0; t <= t1; t += (t1 - t0) / 37.0) {
    c.ReferenceAt(t, pr.data(), dpr.data());
    c.ReferenceAt(t + h, pp.data(), tmp.data());
    c.ReferenceAt(t - h, pm.data(), tmp.data());
    for (int a = 0; a < dim; ++a) {
      CAPTURE(t, a);
      CHECK(dpr[a] == Approx((pp[a] - pm[a]) / (2 * h)).margin(1e-7));
    }
  }
}

}  // namespace

TEST_CASE("Constant command returns its velocity everywhere", "[sim][command]") {
  CommandSpec c;
  c.velocity = V2(2.0, -2.0);
  REQUIRE(c.Validate(2).empty());
  CHECK(!c.HasGoal());
  double v[2];
  for (double t : {0.0, 3.7, 1e4}) {
    const double p[2] = {t, -t};
    c.Evaluate(t, p, v);
    CHECK(v[0] == 2.0);
    CHECK(v[1] == -2.0);
    CHECK(!c.AtGoal(p));
  }
}

TEST_CASE("Sinusoid reference: closed form, derivative and tracking law", "[sim][command]") {
  const VectorXd center = V2(0.3, -0.2), amp = V2(1.0, -0.5), phase = V2(0.4, -1.1);
  const double period = 7.0, gain = 1.7;
  const CommandSpec c = Sinusoid(center, amp, phase, period, gain);
  REQUIRE(c.Validate(2).empty());
  const double w = 2 * kPi / period;
  double pr[2], dpr[2], v[2];
  for (double t : {0.0, 0.9, 4.2, 13.0}) {
    c.ReferenceAt(t, pr, dpr);
    for (int a = 0; a < 2; ++a) {
      CHECK(pr[a] == Approx(center[a] + amp[a] * std::cos(w * t + phase[a])).margin(1e-14));
    }
    const double p[2] = {1.0, 2.0};
    c.Evaluate(t, p, v);
    for (int a = 0; a < 2; ++a) {
      // v^c = -k (p - p^r) + dp^r/dt, with dp^r/dt differentiated by hand.
      const double d = -amp[a] * w * std::sin(w * t + phase[a]);
      CHECK(v[a] == Approx(-gain * (p[a] - pr[a]) + d).margin(1e-13));
    }
  }
  CheckDerivativeByFiniteDifference(c, 2, 0.0, 14.0);
  // On the reference, the command is the reference velocity.
  c.ReferenceAt(2.5, pr, dpr);
  c.Evaluate(2.5, pr, v);
  CHECK(v[0] == dpr[0]);
  CHECK(v[1] == dpr[1]);
}

TEST_CASE("Sec. VI-C references of sec6c.yaml are the paper's", "[sim][command]") {
  const safeqp::LoadResult r =
      safeqp::LoadScenarioFile(std::string(SAFEQP_SOURCE_DIR) + "/scenarios/paper/sec6c.yaml");
  REQUIRE(r.ok());
  const auto& agents = r.scenario.agents;
  REQUIRE(agents.size() == 3);
  // SPEC section 5: c = cos(2 pi t / 15), p^r_1 = -[c, c], p^r_2 = [c - 0.23, c + 0.23],
  // p^r_3 = [c + 0.23, c - 0.23]; v^c_i = -1.7 (p_i - p^r_i) + dp^r_i/dt.
  auto expected = [](int i, double t, double* pr, double* dpr) {
    const double c = std::cos(2 * kPi * t / 15.0),
                 dc = -2 * kPi / 15.0 * std::sin(2 * kPi * t / 15.0);
    const double off[3][2] = {{0, 0}, {-0.23, 0.23}, {0.23, -0.23}};
    const double sign = i == 0 ? -1.0 : 1.0;
    for (int a = 0; a < 2; ++a) {
      pr[a] = sign * c + off[i][a];
      dpr[a] = sign * dc;
    }
  };
  double pr[2], dpr[2], er[2], edr[2], v[2];
  for (int i = 0; i < 3; ++i) {
    const CommandSpec& c = agents[i].command;
    CHECK(c.type == CommandSpec::Type::kTracking);
    CHECK(c.gain == 1.7);
    for (double t : {0.0, 1.0, 4.1, 7.5, 11.0, 15.0}) {
      CAPTURE(i, t);
      c.ReferenceAt(t, pr, dpr);
      expected(i, t, er, edr);
      for (int a = 0; a < 2; ++a) {
        CHECK(pr[a] == Approx(er[a]).margin(1e-14));
        CHECK(dpr[a] == Approx(edr[a]).margin(1e-14));
      }
      const double p[2] = {0.1 * i, -0.2};
      c.Evaluate(t, p, v);
      for (int a = 0; a < 2; ++a)
        CHECK(v[a] == Approx(-1.7 * (p[a] - er[a]) + edr[a]).margin(1e-13));
    }
    // The agents start on their references.
    expected(i, 0.0, er, edr);
    CHECK(agents[i].position[0] == Approx(er[0]).margin(1e-15));
    CHECK(agents[i].position[1] == Approx(er[1]).margin(1e-15));
  }
  agents[0].command.ReferenceAt(0.0, pr, dpr);
  CHECK(pr[0] == -1.0);
  CHECK(pr[1] == -1.0);
}

TEST_CASE("Circle reference has its radius and speed 2 pi r / period", "[sim][command]") {
  const double radius = 1.3, period = 6.0, phase = 0.7;
  const CommandSpec c = Circle(V2(0.5, -1.0), radius, period, phase);
  REQUIRE(c.Validate(2).empty());
  double pr[2], dpr[2];
  for (double t = 0.0; t < 12.0; t += 0.37) {
    c.ReferenceAt(t, pr, dpr);
    CHECK(std::hypot(pr[0] - 0.5, pr[1] + 1.0) == Approx(radius).epsilon(1e-14));
    CHECK(std::hypot(dpr[0], dpr[1]) == Approx(2 * kPi * radius / period).epsilon(1e-14));
    // Velocity tangent to the circle, counter-clockwise.
    CHECK((pr[0] - 0.5) * dpr[0] + (pr[1] + 1.0) * dpr[1] == Approx(0.0).margin(1e-13));
    CHECK((pr[0] - 0.5) * dpr[1] - (pr[1] + 1.0) * dpr[0] > 0.0);
  }
  c.ReferenceAt(0.0, pr, dpr);
  CHECK(pr[0] == Approx(0.5 + radius * std::cos(phase)).margin(1e-15));
  CHECK(pr[1] == Approx(-1.0 + radius * std::sin(phase)).margin(1e-15));
  c.ReferenceAt(period, pr, dpr);  // one period later, same point
  CHECK(pr[0] == Approx(0.5 + radius * std::cos(phase)).margin(1e-14));
  CheckDerivativeByFiniteDifference(c, 2, 0.0, 6.0);

  SECTION("3-D: the third axis stays at the centre") {
    CommandSpec c3 = c;
    c3.center = (VectorXd(3) << 0.5, -1.0, 2.0).finished();
    REQUIRE(c3.Validate(3).empty());
    double p3[3], d3[3], v3[3];
    c3.ReferenceAt(1.1, p3, d3);
    CHECK(p3[2] == 2.0);
    CHECK(d3[2] == 0.0);
    const double p[3] = {0.0, 0.0, 1.0};
    c3.Evaluate(1.1, p, v3);
    CHECK(v3[2] == Approx(-2.0 * (1.0 - 2.0)).margin(1e-15));
  }
}

TEST_CASE("Waypoint reference interpolates and holds before and after", "[sim][command]") {
  const CommandSpec c = Waypoints();
  REQUIRE(c.Validate(2).empty());
  double pr[2], dpr[2];
  // Held at the first point before t_0 and at the last after t_last.
  for (double t : {-5.0, 0.0, 1.0}) {
    c.ReferenceAt(t, pr, dpr);
    CHECK(pr[0] == 0.0);
    CHECK(pr[1] == 0.0);
    CHECK(dpr[0] == 0.0);
    CHECK(dpr[1] == 0.0);
  }
  for (double t : {4.0, 4.5, 100.0}) {
    c.ReferenceAt(t, pr, dpr);
    CHECK(pr[0] == 2.0);
    CHECK(pr[1] == 1.0);
    CHECK(dpr[0] == 0.0);
    CHECK(dpr[1] == 0.0);
  }
  // Linear in between, derivative the constant slope of each segment.
  for (double t = 1.05; t < 3.0; t += 0.1) {
    c.ReferenceAt(t, pr, dpr);
    const double s = (t - 1.0) / 2.0;
    CHECK(pr[0] == Approx(2.0 * s).margin(1e-14));
    CHECK(pr[1] == Approx(-1.0 * s).margin(1e-14));
    CHECK(dpr[0] == Approx(1.0).margin(1e-14));
    CHECK(dpr[1] == Approx(-0.5).margin(1e-14));
  }
  for (double t = 3.05; t < 4.0; t += 0.1) {
    c.ReferenceAt(t, pr, dpr);
    CHECK(pr[0] == Approx(2.0).margin(1e-14));
    CHECK(pr[1] == Approx(-1.0 + 2.0 * (t - 3.0)).margin(1e-14));
    CHECK(dpr[0] == Approx(0.0).margin(1e-14));
    CHECK(dpr[1] == Approx(2.0).margin(1e-14));
  }
  // Continuous at the interior waypoint.
  c.ReferenceAt(3.0, pr, dpr);
  CHECK(pr[0] == Approx(2.0).margin(1e-14));
  CHECK(pr[1] == Approx(-1.0).margin(1e-14));
  // Away from the corners the central difference agrees.
  CheckDerivativeByFiniteDifference(c, 2, 1.01, 2.99);
  CheckDerivativeByFiniteDifference(c, 2, 3.01, 3.99);
  // Tracking law.
  double v[2];
  const double p[2] = {1.0, 1.0};
  c.Evaluate(2.0, p, v);
  CHECK(v[0] == Approx(-1.5 * (1.0 - 1.0) + 1.0).margin(1e-14));
  CHECK(v[1] == Approx(-1.5 * (1.0 + 0.5) - 0.5).margin(1e-14));

  SECTION("a single waypoint is held for ever") {
    CommandSpec one = c;
    one.waypoint_times = {2.0};
    one.waypoints = {V2(1.0, -1.0)};
    REQUIRE(one.Validate(2).empty());
    for (double t : {0.0, 2.0, 9.0}) {
      one.ReferenceAt(t, pr, dpr);
      CHECK(pr[0] == 1.0);
      CHECK(pr[1] == -1.0);
      CHECK(dpr[0] == 0.0);
    }
  }
}

TEST_CASE("goto_goal obeys its speed limit and points at the goal", "[sim][command]") {
  const VectorXd goal = V2(1.0, 2.0);
  const CommandSpec c = GotoGoal(goal, 0.8, 0.5, 0.05);
  REQUIRE(c.Validate(2).empty());
  CHECK(c.HasGoal());
  double v[2];
  for (auto pp : {V2(-3.0, 0.0), V2(1.2, 2.1), V2(1.0, 10.0), V2(1.5, 2.0)}) {
    c.Evaluate(0.0, pp.data(), v);
    const double dx = goal[0] - pp[0], dy = goal[1] - pp[1], dist = std::hypot(dx, dy);
    const double speed = std::hypot(v[0], v[1]);
    CAPTURE(pp[0], pp[1]);
    CHECK(speed <= 0.5 * (1.0 + 1e-15));
    CHECK(speed == Approx(std::min(0.8 * dist, 0.5)).epsilon(1e-14));
    // Parallel to the direction to the goal, and pointing at it.
    CHECK(v[0] * dy - v[1] * dx == Approx(0.0).margin(1e-14));
    CHECK(v[0] * dx + v[1] * dy > 0.0);
  }
  c.Evaluate(0.0, goal.data(), v);
  CHECK(v[0] == 0.0);
  CHECK(v[1] == 0.0);
}

TEST_CASE("AtGoal is true within the tolerance only", "[sim][command]") {
  const CommandSpec c = GotoGoal(V2(1.0, 2.0), 1.0, 1.0, 0.05);
  const double in[2] = {1.03, 2.039}, out[2] = {1.04, 2.04}, edge[2] = {1.0, 2.05};
  CHECK(c.AtGoal(in));
  CHECK(!c.AtGoal(out));
  CHECK(c.AtGoal(edge));  // |p - goal| <= tolerance
  CommandSpec tracking = Waypoints();
  CHECK(!tracking.HasGoal());
  CHECK(!tracking.AtGoal(in));
}

TEST_CASE("CommandSpec::Validate reports every problem", "[sim][command]") {
  SECTION("constant") {
    CommandSpec c;
    CHECK(HasPath(c.Validate(2), "velocity", "2 entries"));
    c.velocity = V2(1.0, std::nan(""));
    CHECK(HasPath(c.Validate(2), "velocity", "finite"));
    c.velocity = V2(1.0, 0.0);
    CHECK(HasPath(c.Validate(3), "velocity", "3 entries"));
  }
  SECTION("sinusoid") {
    CommandSpec c = Sinusoid(V2(0, 0), V2(1, 1), V2(0, 0), 15.0, 1.7);
    REQUIRE(c.Validate(2).empty());
    c.gain = 0.0;
    c.period = -1.0;
    c.amplitude = VectorXd::Ones(3);
    c.phase = VectorXd();
    const Problems ps = c.Validate(2);
    INFO(Dump(ps));
    CHECK(HasPath(ps, "gain", "> 0"));
    CHECK(HasPath(ps, "reference.period", "> 0"));
    CHECK(HasPath(ps, "reference.amplitude", "2 entries"));
    CHECK(HasPath(ps, "reference.phase", "2 entries"));
    CHECK(ps.size() == 4);
    c = Sinusoid(V2(0, 0), V2(1, 1), V2(0, 0), 15.0, -1.0);
    CHECK(HasPath(c.Validate(2), "gain"));
  }
  SECTION("circle") {
    CommandSpec c = Circle(V2(0, 0), 1.0, 5.0, 0.0);
    REQUIRE(c.Validate(2).empty());
    c.radius = 0.0;
    c.circle_phase = std::numeric_limits<double>::infinity();
    c.center = VectorXd::Zero(1);
    const Problems ps = c.Validate(2);
    INFO(Dump(ps));
    CHECK(HasPath(ps, "reference.radius", "> 0"));
    CHECK(HasPath(ps, "reference.phase", "finite"));
    CHECK(HasPath(ps, "reference.center", "2 entries"));
  }
  SECTION("waypoints: times must increase strictly") {
    CommandSpec c = Waypoints();
    c.waypoint_times = {1.0, 1.0, 4.0};
    CHECK(HasPath(c.Validate(2), "reference.points[1].t", "strictly increasing"));
    c.waypoint_times = {1.0, 3.0, 2.0};
    CHECK(HasPath(c.Validate(2), "reference.points[2].t", "strictly increasing"));
    c.waypoint_times = {1.0, std::nan(""), 4.0};
    CHECK(HasPath(c.Validate(2), "reference.points[1].t"));
  }
  SECTION("waypoints: lengths") {
    CommandSpec c = Waypoints();
    c.waypoints[1] = VectorXd::Zero(3);
    CHECK(HasPath(c.Validate(2), "reference.points[1].position", "2 entries"));
    c = Waypoints();
    c.waypoint_times.pop_back();  // three points, two times
    CHECK(HasPath(c.Validate(2), "reference.points", "each with a time"));
    c = Waypoints();
    c.waypoints.pop_back();  // two points, three times
    CHECK(HasPath(c.Validate(2), "reference.points", "each with a time"));
    c.waypoints.clear();
    c.waypoint_times.clear();
    CHECK(HasPath(c.Validate(2), "reference.points", "at least one"));
    c = Waypoints();
    c.gain = 0.0;
    CHECK(HasPath(c.Validate(2), "gain", "> 0"));
  }
  SECTION("goto_goal") {
    CommandSpec c = GotoGoal(V2(0, 0), 1.0, 1.0, 0.05);
    REQUIRE(c.Validate(2).empty());
    c.gain = -2.0;
    c.vmax = 0.0;
    c.tolerance = std::nan("");
    c.goal = VectorXd::Zero(3);
    const Problems ps = c.Validate(2);
    INFO(Dump(ps));
    CHECK(HasPath(ps, "gain"));
    CHECK(HasPath(ps, "vmax"));
    CHECK(HasPath(ps, "tolerance"));
    CHECK(HasPath(ps, "goal", "2 entries"));
  }
}

TEST_CASE("Command type names", "[sim][command]") {
  CHECK(std::string(safeqp::ToString(CommandSpec::Type::kConstant)) == "constant");
  CHECK(std::string(safeqp::ToString(CommandSpec::Type::kTracking)) == "tracking");
  CHECK(std::string(safeqp::ToString(CommandSpec::Type::kGotoGoal)) == "goto_goal");
  CHECK(std::string(safeqp::ToString(CommandSpec::Reference::kSinusoid)) == "sinusoid");
  CHECK(std::string(safeqp::ToString(CommandSpec::Reference::kCircle)) == "circle");
  CHECK(std::string(safeqp::ToString(CommandSpec::Reference::kWaypoints)) == "waypoints");
}
