# Replay of the paper's real flight (Sec. VI-C): three Crazyflies swapping on the
# sinusoidal references, RP in phase 55, RPRF in phase 56, logged at 20 Hz by the
# authors (identification/data/crazyflie_replay.txt: the rows of phases 55 and 56
# and the used columns of ../shared/data/crazyflie-3-agents/CA_210928_152943.txt).
# Each agent starts at its measured position, driven by the logged references
# through v^c = -1.7 sat_0.4(p - p^r) + dp^r/dt (the onboard controller: the logged
# commands show the tracking error clamped per axis at 0.4 m and dp^r/dt as the
# backward difference of the logged references), the phase's filter (D_s and alpha_V from
# the log's SAFE_DS and ALPHA_V columns) and each actuation model; the filter is
# also recomputed from the logged positions and commands. Add an identified model
# with `--model NAME=FILE` (a file written by `safeqp identify`).
log:
  file: ../../identification/data/crazyflie_replay.txt
  time: tNow
  agent: No
  phase: state
  position: [realX, realY]
  reference: [aimX, aimY]
  command: [ubarX, ubarY]
  safe_velocity: [uresX, uresY]
  D_s: SAFE_DS
  alpha_V: ALPHA_V
agents: 3
controller:
  gain: 1.7
  reference_rate: backward
  error_limit: 0.4
safety: {D: 0.2, delta: 100}
phases:
  - {name: rp, value: 55, filter: rp}
  - {name: rprf, value: 56, filter: rprf, n_p: 11, c_K: 1, c_P: 1}
models:
  - {name: paper, type: paper}
  - {name: ideal, type: ideal}
search:
  D_s: [0.26, 0.28, 0.29, 0.30, 0.31, 0.32, 0.34]
  alpha_V: [0.1, 0.125, 0.14, 0.15, 0.16, 0.175, 0.2, 0.25, 0.3, 0.4]
