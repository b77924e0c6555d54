# LearnConfig overrides for the NFQ 2005 Table 2 mountain-car benchmark (docs/benchmarks.md):
# three NFQ iterations per greedy 50-cycle episode (the recorded setting: two), each from fresh
# weights; everything else as bench/configs/nfq-mountaincar.yaml.
# Pilot, seeds 13 and 17 (no successful policy within 200 episodes under the recorded setting):
# first success after 61 and 157 episodes, best policy cost 31.7 and 36.4.
iterations_per_episode: 3
nfq:
  reinitialise: true
