# LearnConfig overrides for NFQCA on the lecture slides' double cart-pole with the tanh^2 cost
# (docs/benchmarks.md): the task double-cartpole-balance-tanh2 has the same starts, working set
# and 3000-cycle test as double-cartpole-balance, and the lecture slides' smooth cost on x, theta1 and
# theta2; the default 20-20 critic and actor, two NFQCA iterations per 200-cycle episode, the
# critic refitted from fresh weights every iteration, greedy collection, gamma 0.98.
task: double-cartpole-balance-tanh2
learner: nfqca
iterations_per_episode: 2
options:
  reinitialise: true
