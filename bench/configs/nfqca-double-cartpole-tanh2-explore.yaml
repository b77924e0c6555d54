# LearnConfig overrides for NFQCA on the lecture slides' double cart-pole with the tanh^2 cost and the
# slides' exploration (docs/benchmarks.md): as nfqca-double-cartpole-tanh2.yaml (20-20 critic and
# actor, two NFQCA iterations per 200-cycle episode, the critic refitted from fresh weights,
# gamma 0.98), but collecting epsilon-greedily as the lecture slides' double cart-pole setup does: with
# probability 0.15 a cycle's voltage is drawn uniformly from [-6, 6] V instead of the policy's.
# Pilots (seeds 1 and 2, which found no policy within 200 greedy episodes): first success after
# 146 and 130 episodes.
task: double-cartpole-balance-tanh2
learner: nfqca
iterations_per_episode: 2
epsilon: 0.15
options:
  reinitialise: true
  exploration_noise: uniform
