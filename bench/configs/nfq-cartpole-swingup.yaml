# LearnConfig overrides for the cart-pole swing-up benchmark (docs/benchmarks.md): two NFQ
# iterations per 250-cycle greedy episode, each from fresh weights, the default 20-20 sigmoid
# state-action network (the mountain car's recorded setting). Pilot, seed 0: first successful
# policy after 83 episodes, best (148.9 cycles to upright) after 99.
# The earlier pilot setting (3 iterations, 32-32 tanh trunk, 10% random actions) found no
# successful policy in 71 episodes.
iterations_per_episode: 2
epsilon: 0.0
nfq:
  reinitialise: true
  hidden: [20, 20]
