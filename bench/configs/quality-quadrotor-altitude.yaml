# The quality table's learned controller of quadrotor-altitude (loopfit bench run quality): the
# quadrotor study's "NFQ delta precise" (bench/scripts/quadrotor_study.py, with its reasons in
# docs/notebook.md): NFQ choosing pwm increments on quadrotor-altitude-delta-precise (two tanh^2
# altitude terms, at 0.3 m and 0.05 m, and an L1 increment penalty), its first 20 episodes flown
# by the GA-tuned PID behind the increments, gamma 0.995, 2 iterations per episode, 10 %
# random increments, the state-action network 20-20, fresh weights every fit, here through the
# compiled Rprop kernel. Judged on quadrotor-altitude holding the chosen pwm. Pilot seeds
# 100-101 (docs/notebook.md): best policies below the PID's cycles outside the goal.
task: quadrotor-altitude-delta-precise
gamma: 0.995
iterations_per_episode: 2
epsilon: 0.1
prior: pid
prior_episodes: 20
settings:
  reinitialise: true
  hidden: [20, 20]
  hint_to_goal_repeat: 0
  rprop: {kernel: compiled}
episodes: 100
