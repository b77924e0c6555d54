# LearnConfig overrides for the lecture slides' magnetic levitation with NFQCA (docs/benchmarks.md):
# the lecture slides' network sizes (critic 5-15-20-1, actor 4-15-1), one NFQCA iteration per 160-cycle
# episode, fresh critic weights before every critic fit, gamma 0.95 instead of the task's 0.98,
# greedy collection (epsilon 0; the slides explored epsilon-greedily with 0.15).
# Pilots (seed 0, 100 episodes): with kept critic weights no setting succeeded (the weights grew
# to ~1e5 and Q became a staircase); with fresh critic weights at gamma 0.95: first success at
# episode 64, best 6.2 cycles outside the goal (episode 94).
learner: nfqca
gamma: 0.95
iterations_per_episode: 1
epsilon: 0.0
options:
  critic_hidden: [15, 20]
  actor_hidden: [15]
  reinitialise: true
