# The recorded Table 2 setting (bench/configs/nfq-mountaincar.yaml: two NFQ iterations per
# greedy 50-cycle episode, each from fresh weights) with three restarts per fit: every
# iteration fits the network three times from fresh weights and keeps the fit with the least
# final MSE on the pattern set (NFQConfig.restarts). Recorded 2026-12-18, docs/benchmarks.md:
# no better than the recorded setting.
iterations_per_episode: 2
nfq:
  reinitialise: true
  restarts: 3
