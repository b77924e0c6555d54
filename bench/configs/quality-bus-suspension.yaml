# The quality table's learned controller of bus-suspension (loopfit bench run quality): NFQCA
# with critic and actor 20-20 sigmoid, fresh critic weights every iteration, hint-to-goal x100
# at rest, Gaussian exploration of 10 % of the actuator range, one iteration per episode, its
# first 20 episodes run by the task's LQR, the compiled critic kernel and the batched actor
# fits. Chosen on pilot seeds 100-101 (docs/notebook.md): without the LQR's episodes and
# hint-to-goal no policy keeps every start inside the suspension travel.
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
episodes: 60
