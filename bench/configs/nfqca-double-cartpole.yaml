# LearnConfig overrides for NFQCA on the lecture slides' double cart-pole (docs/benchmarks.md): the
# default 20-20 critic and actor, two NFQCA iterations per 200-cycle episode, the critic refitted
# from fresh weights every iteration, greedy collection, the task's gamma 0.98, inputs in
# [-6, 6] V. Pilot (seed 0, 400 episodes): see docs/benchmarks.md.
learner: nfqca
iterations_per_episode: 2
options:
  reinitialise: true
