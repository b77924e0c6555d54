# LearnConfig overrides for a Table 2 variant (docs/benchmarks.md): nfq-mountaincar-g098.yaml
# (gamma 0.98) with 10 % random actions in the training episodes (the tests stay greedy).
iterations_per_episode: 2
gamma: 0.98
epsilon: 0.1
nfq:
  reinitialise: true
