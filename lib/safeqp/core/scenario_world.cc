#include "safeqp/core/scenario.h"

namespace safeqp {

SimWorld Scenario::BuildWorld() const {
  SimWorld w;
  w.dim = dimension;
  w.D = safety.D;
  for (size_t i = 0; i < agents.size(); ++i) {
    const AgentSpec& a = agents[i];
    SimAgent s;
    s.name = a.name;
    s.model = a.actuation.Build(dimension, MixSeed(simulation.seed + i));
    s.p0 = a.position;
    s.z0 = Eigen::VectorXd::Zero(s.model->state_dim());
    if (a.initial_velocity.size() == dimension && s.model->state_dim() > 0) {
      s.model->SteadyState(a.initial_velocity.data(), s.z0.data());
    }
    s.command = a.command;
    w.agents.push_back(std::move(s));
  }
  for (const ObstacleSpec& o : obstacles) {
    w.obstacle_names.push_back(o.name);
    for (int k = 0; k < dimension; ++k) w.obstacles.push_back(o.position[k]);
  }
  return w;
}

}  // namespace safeqp
