# LearnConfig overrides for the cart-pole swing-up benchmark (docs/benchmarks.md): averaged
# fitted Q (the mean Q of the last three fits, NFQConfig.average) with four NFQ iterations per
# 250-cycle greedy episode, each from fresh weights, 20-20 sigmoid network.
# Pilot, seed 1: first successful policy after 84 episodes (three iterations with averaging:
# 107; three iterations averaging the last five fits: 89).
iterations_per_episode: 4
epsilon: 0.0
nfq:
  reinitialise: true
  hidden: [20, 20]
  average: 3
