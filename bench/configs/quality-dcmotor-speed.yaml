# The quality table's learned controller of dcmotor-speed (loopfit bench run quality): NFQ with
# Riedmiller et al. 2009's action set of voltage steps (+-0.3, +-0.1, +-0.01, 0 V per cycle) on
# dcmotor-speed-tanh2 (the minimum-time cost plus a tanh^2 term on the speed error that reaches
# 95 % of 0.01 at the 0.02 rad/s tolerance, so the error is pulled to 0 inside the goal),
# gamma 0.98 (the tanh^2 term is never exactly 0), its first 20 episodes run by the GA-tuned PI
# (demonstrations near the set-point), 2 iterations per episode, 10 % random actions, 20-20
# state-action network, fresh weights every fit, the compiled Rprop kernel. Judged on
# dcmotor-speed. Chosen on pilot seeds 100-101 (docs/notebook.md): without the PI's episodes NFQ
# and NFQCA leave the goal in 250 to 300 of 300 cycles after 80 episodes; with them the best
# policies of episodes 40 to 64 leave it in 38 to 50 cycles (60 episodes: the time the table had).
task: dcmotor-speed-tanh2
gamma: 0.98
iterations_per_episode: 2
epsilon: 0.1
prior: pid
prior_episodes: 20
settings:
  reinitialise: true
  hidden: [20, 20]
  rprop: {kernel: compiled}
episodes: 60
