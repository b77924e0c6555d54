# The quality table's learned controller of double-cartpole-balance (loopfit bench run quality):
# NFQCA learning on the lecture slides' tanh^2 cost (double-cartpole-balance-tanh2: the same
# starts, working set and 3000-cycle test; measured on double-cartpole-balance itself) with the
# slides' epsilon-greedy exploration, as bench/configs/nfqca-double-cartpole-tanh2-explore.yaml
# (there with its reasons), and that run's 200 episodes: the setting with which all 5 trials
# balanced every test start (after 90 to 146 episodes). nfqca-double-cartpole.yaml, the
# avoidance-cost pilot setting, balanced no test set within 385 episodes (docs/notebook.md).
# Here the fits run through the compiled critic kernel and the batched actor fits (the same
# arithmetic to float32 rounding, about twice as fast in lockstep).
task: double-cartpole-balance-tanh2
learner: nfqca
iterations_per_episode: 2
epsilon: 0.15
settings:
  reinitialise: true
  exploration_noise: uniform
  critic_rprop: {kernel: compiled}
  actor_rprop: {epochs: 100, kernel: compiled}
episodes: 200
