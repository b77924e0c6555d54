# The recorded Table 2 setting (bench/configs/nfq-mountaincar.yaml: two NFQ iterations per
# greedy 50-cycle episode, each from fresh weights) with an ensemble of three fitted Q whose
# mean is tested, while every training episode follows the greedy policy of one member drawn
# at random (NFQConfig.member_exploration; randomised value functions, as bootstrapped DQN
# explores). Recorded 2026-12-18, docs/benchmarks.md.
iterations_per_episode: 2
nfq:
  reinitialise: true
  ensemble: 3
  member_exploration: true
