# LearnConfig overrides for the NFQ 2005 Table 2 mountain-car benchmark (docs/benchmarks.md):
# two NFQ iterations per greedy 50-cycle episode, each from fresh weights (kept weights left
# five of eight trials without a successful policy in 300 episodes: the earlier record in
# bench/results/nfq-mountaincar-kept-weights). Everything else is the library default: 5-5
# sigmoid hidden layers (3-5-5-1 with the action input), 300 Rprop epochs, hint-to-goal x100,
# the task's gamma 1 and c_trans 0.01.
iterations_per_episode: 2
nfq:
  reinitialise: true
