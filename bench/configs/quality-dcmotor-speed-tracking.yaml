# The quality table's learned controller of dcmotor-speed-tracking (loopfit bench run quality):
# the setting of dcmotor-speed (bench/configs/quality-dcmotor-speed.yaml, chosen on that task's
# pilot seeds 100-101) on dcmotor-speed-tracking-tanh2, judged on dcmotor-speed-tracking.
task: dcmotor-speed-tracking-tanh2
gamma: 0.98
iterations_per_episode: 2
epsilon: 0.1
prior: pid
prior_episodes: 20
settings:
  reinitialise: true
  hidden: [20, 20]
  rprop: {kernel: compiled}
episodes: 60
