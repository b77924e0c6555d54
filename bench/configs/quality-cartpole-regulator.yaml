# The quality table's learned controller of cartpole-regulator (loopfit bench run quality):
# NFQCA learning through force increments (at most 2 N per cycle) on a smooth cost
# (cartpole-regulator-smooth: minimum time + tanh^2 on x and theta + 0.001 per N of force
# change; the regulator's starts, goal, failures and test set, measured on cartpole-regulator
# itself with the policy holding its force), critic and actor 20-20 sigmoid, fresh critic
# weights every iteration, hint-to-goal x100, Gaussian exploration of 10 % of the increment
# range, one iteration per episode, the compiled critic kernel and the batched actor fits.
# Chosen on pilot seeds 100-103 (docs/notebook.md): 4 of 4 succeed, best policies 81.4 to
# 119.8 cycles outside the goal; NFQ 2005 Table 3's setting (nfq-cartpole-regulator.yaml)
# gives 262 over its 20 trials and switches +-10 N every cycle.
task: cartpole-regulator-smooth
learner: nfqca
iterations_per_episode: 1
epsilon: 0.1
settings:
  critic_hidden: [20, 20]
  actor_hidden: [20, 20]
  reinitialise: true
  hint_to_goal_repeat: 100
  critic_rprop: {kernel: compiled}
  actor_rprop: {epochs: 100, kernel: compiled}
episodes: 200
