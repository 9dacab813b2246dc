# Liveness on the 32-agent circle swap (scenarios/more/circle32_liveness.yaml, beyond the
# paper): RP, RPRF with the paper's braking latch, and RPRF with the braking release
# (rprf_release), each without a deadlock-breaking command, with the right-hand rule and
# with the seeded perturbation. The results table gives per run reached_goal (of
# goal_agents), deadlocked_agents, braked_agents and collision; plot with
# tools/plot_sweep.py OUT.h5 --metric reached_goal. README.md, "Liveness", has the table.
base: ../more/circle32_liveness.yaml
seed: 1
axes:
  - {path: "simulation.deadlock_breaking", values: [{rule: none}, {rule: right_hand}, {rule: perturb}]}
