# LearnConfig overrides for the chemical-reactor benchmark (docs/benchmarks.md): three NFQ
# iterations per 200-cycle episode, each from fresh weights, on a network with one output per
# action (state in, Q of the three heating changes out) and a 20-20 tanh trunk (the slides: an
# MLP 3-20-1); gamma 0.98 instead of the task's 1 (with gamma 1 the NoTG values drift, as on
# the cart-pole regulator). Pilot: the 5-5 sigmoid state-action network found no successful
# policy in 80 episodes.
gamma: 0.98
iterations_per_episode: 3
nfq:
  reinitialise: true
  hidden: [20, 20]
  q_form: per_action
  hidden_activation: tanh
