# The quality table's learned controller of aircraft-pitch (loopfit bench run quality): NFQCA
# with critic and actor 20-20 sigmoid, fresh critic weights every iteration, hint-to-goal x100
# at the set-point, Gaussian exploration of 10 % of the elevator range, one iteration per
# episode, its first 20 episodes flown by the task's LQR (demonstrations of the pitch-up that
# keeps the angle of attack inside its limit), the compiled critic kernel and the batched actor
# fits. Chosen on pilot seeds 100-101 (docs/notebook.md): without the LQR's episodes and
# hint-to-goal the policies reach the goal in about 26 cycles but lose the angle of attack from
# 1 to 5 of 100 starts.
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
prior: lqr
prior_episodes: 20
episodes: 120
