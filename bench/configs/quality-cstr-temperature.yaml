# The quality table's learned controller of cstr-temperature (loopfit bench run quality): the
# chemical-reactor benchmark's recorded NFQ setting, as bench/configs/nfq-cstr.yaml (there with
# its reasons), and that benchmark's 100 episodes (its five trials succeeded after 46 to 57).
gamma: 0.98
iterations_per_episode: 3
settings:
  reinitialise: true
  hidden: [20, 20]
  q_form: per_action
  hidden_activation: tanh
episodes: 100
