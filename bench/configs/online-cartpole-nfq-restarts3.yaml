# NFQ's LearnConfig overrides for Ali's cart-pole dissertation study (docs/benchmarks.md,
# `loopfit bench online-cartpole-study --nfq-config ...`): the study's setting (three
# iterations per episode, each from fresh weights) with every fit made three times from fresh
# weights and the fit with the least final MSE kept (`restarts: 3`). Chosen on the pilot seeds
# 100-109, not on the study's seeds 0-9.
iterations_per_episode: 3
nfq:
  reinitialise: true
  restarts: 3
