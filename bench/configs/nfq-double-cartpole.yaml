# LearnConfig overrides for discrete NFQ on the lecture slides' double cart-pole (docs/benchmarks.md):
# a 20-20 sigmoid state-action network, two NFQ iterations per 200-cycle episode, each from
# fresh weights, no hint-to-goal (an avoidance task has no goal), greedy collection, the task's
# gamma 0.98. Pilot (seed 0, 400 episodes): see docs/benchmarks.md.
iterations_per_episode: 2
nfq:
  hidden: [20, 20]
  reinitialise: true
  hint_to_goal_repeat: 0
