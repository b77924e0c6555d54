# The quality table's learned controller of maglev-regulator (loopfit bench run quality): the
# maglev benchmark's recorded NFQCA setting, as bench/configs/nfqca-maglev.yaml (there with its
# reasons: the slides' network sizes, fresh critic weights, gamma 0.95, greedy collection), and
# that benchmark's 100 episodes (4 of its 5 trials succeeded within them).
learner: nfqca
gamma: 0.95
iterations_per_episode: 1
epsilon: 0.0
settings:
  critic_hidden: [15, 20]
  actor_hidden: [15]
  reinitialise: true
episodes: 100
