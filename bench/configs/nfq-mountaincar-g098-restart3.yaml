# LearnConfig overrides for a Table 2 variant (docs/benchmarks.md): nfq-mountaincar-g098.yaml
# (gamma 0.98) with every fit made three times from fresh weights, the least-MSE fit kept
# (nfq-mountaincar-restart3.yaml's restarts at gamma 1 made the successful trials faster and
# left more trials without a success; gamma 0.98 left fewer without one).
iterations_per_episode: 2
gamma: 0.98
nfq:
  reinitialise: true
  restarts: 3
