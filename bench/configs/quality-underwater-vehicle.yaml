# The quality table's learned controller of underwater-vehicle (loopfit bench run quality):
# NFQCA with critic and actor 20-20 sigmoid, fresh critic weights every iteration,
# hint-to-goal x100 at the set-point, Gaussian exploration of 10 % of the thrust range, one
# iteration per episode, the compiled critic kernel and the batched actor fits. Chosen on pilot
# seeds 100-101 (docs/notebook.md): without hint-to-goal no policy reaches the goal in 30
# episodes; with it the best policies come within 10 episodes and later ones swing between 31
# and 800 cycles outside the goal, so 40 episodes. Learned on underwater-vehicle-tanh2 (the
# minimum-time cost plus a tanh^2 term on the speed error at the tolerance, judged on
# underwater-vehicle): on the same pilot seeds the steady-state error falls from about 0.07 to
# 0.024 and 0.0032 m/s at the same cycles outside the goal (28.2 and 28.3).
task: underwater-vehicle-tanh2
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
episodes: 40
