# LearnConfig overrides for a Table 2 variant (docs/benchmarks.md): the recorded setting
# (nfq-mountaincar.yaml: two NFQ iterations per greedy 50-cycle episode, each from fresh
# weights) with a discount of 0.98 instead of the paper's 1. With gamma 1 a state from which
# the greedy policy never reaches the goal drifts to the sigmoid's ceiling 1, the failure
# cost; at 0.98 it settles at c_trans / (1 - gamma) = 0.5, below a failure.
iterations_per_episode: 2
gamma: 0.98
nfq:
  reinitialise: true
