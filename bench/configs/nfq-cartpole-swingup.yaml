# LearnConfig overrides for the cart-pole swing-up benchmark (pilot setting, docs/benchmarks.md):
# three NFQ iterations per 250-cycle episode from fresh weights, a 32-32 tanh trunk with the
# sigmoid output, 10% random actions during collection. Not yet a setting that learns the
# swing-up: one trial of 71 episodes found no successful policy.
iterations_per_episode: 3
epsilon: 0.1
nfq:
  reinitialise: true
  hidden: [32, 32]
  hidden_activation: tanh
