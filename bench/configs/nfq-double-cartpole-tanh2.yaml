# LearnConfig overrides for discrete NFQ on the lecture slides' double cart-pole with the tanh^2 cost
# (docs/benchmarks.md): the task double-cartpole-balance-tanh2 (same starts, working set and
# 3000-cycle test as double-cartpole-balance; the lecture slides' smooth cost on x, theta1, theta2),
# the five voltages {-6, -3, 0, 3, 6} V, a 20-20 sigmoid Q network refitted from fresh weights
# in each of two NFQ iterations per 200-cycle episode, greedy collection, gamma 0.98.
task: double-cartpole-balance-tanh2
iterations_per_episode: 2
nfq:
  hidden: [20, 20]
  reinitialise: true
  hint_to_goal_repeat: 0
