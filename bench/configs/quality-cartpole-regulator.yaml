# The quality table's learned controller of cartpole-regulator (loopfit bench run quality): NFQ
# 2005 Table 3's recorded setting, as bench/configs/nfq-cartpole-regulator.yaml (there with its
# reasons), and that benchmark's 500 episodes. LearnConfig overrides; "episodes" is the budget.
gamma: 0.98
iterations_per_episode: 3
nfq:
  reinitialise: true
episodes: 500
