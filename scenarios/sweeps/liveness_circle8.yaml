# Liveness on the 8-agent circle swap (scenarios/more/circle8_liveness.yaml, beyond the
# paper): RP, RPRF with the paper's braking latch, and RPRF with the braking release
# (rprf_release), each without a deadlock-breaking command, with the right-hand rule, with
# the seeded perturbation, and with keep_right (the right-hand bias from the neighbours ahead
# within 2.5 m, up to 1.2 rad, before any jam; the right-hand episodes when stuck). The results table gives per run reached_goal (of
# goal_agents), deadlocked_agents, braked_agents and collision; plot with
# tools/plot_sweep.py OUT.h5 --metric reached_goal. README.md, "Liveness", has the table.
base: ../more/circle8_liveness.yaml
seed: 1
axes:
  - {path: "simulation.deadlock_breaking", values: [{rule: none}, {rule: right_hand}, {rule: perturb},
                                                     {rule: keep_right, angle: 1.2, range: 2.5}]}
