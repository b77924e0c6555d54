# The quality table's learned controller of mobile-robot-positioning (loopfit bench run
# quality): NFQ (state-action network 20-20 sigmoid, hint-to-goal x100 at the origin, the
# defaults), gamma 0.98, 3 iterations per episode, 10 % random actions, fresh weights every fit,
# the compiled Rprop kernel. Chosen on pilot seeds 100-101 (docs/notebook.md): NFQCA without
# hint-to-goal fails from one test start in all of 150 episodes.
gamma: 0.98
iterations_per_episode: 3
epsilon: 0.1
settings:
  reinitialise: true
  hidden: [20, 20]
  rprop: {kernel: compiled}
episodes: 100
