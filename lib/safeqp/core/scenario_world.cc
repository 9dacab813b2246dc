#include <memory>
#include <utility>
#include <vector>

#include "safeqp/core/scenario.h"

namespace safeqp {

SimWorld Scenario::BuildWorld() const {
  SimWorld w;
  w.dim = dimension;
  w.D = safety.D;
  // Agents whose models are equal share one object (and so one discretisation
  // in the simulator): a deterministic spec builds the same model for every
  // seed. Only the last few distinct specs are compared, so this stays O(N).
  constexpr size_t kShareCandidates = 8;
  std::vector<std::pair<const ActuationSpec*, std::shared_ptr<const ActuationModel>>> shared;
  for (size_t i = 0; i < agents.size(); ++i) {
    const AgentSpec& a = agents[i];
    SimAgent s;
    s.name = a.name;
    if (a.actuation.Deterministic()) {
      for (const auto& [spec, model] : shared) {
        if (spec->SameModel(a.actuation)) {
          s.model = model;
          break;
        }
      }
    }
    if (!s.model) {
      s.model = a.actuation.Build(dimension, MixSeed(simulation.seed + i));
      if (a.actuation.Deterministic()) {
        if (shared.size() == kShareCandidates) shared.erase(shared.begin());
        shared.emplace_back(&a.actuation, s.model);
      }
    }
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
