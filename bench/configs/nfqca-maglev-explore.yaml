# LearnConfig overrides for NFQCA on the lecture slides' magnetic levitation with the slides' exploration
# (docs/benchmarks.md): as nfqca-maglev.yaml (critic 5-15-20-1, actor 4-15-1, one NFQCA
# iteration per 160-cycle episode, the critic refitted from fresh weights, gamma 0.95), but
# collecting epsilon-greedily as the lecture slides' maglev setup does (eps-greedy 0.15): with
# probability 0.15 a cycle's voltage is drawn uniformly from the actuator range instead of the
# policy's. The same change made NFQCA's double cart-pole succeed in 5 of 5 trials (1 of 5
# greedy). Recorded (150 episodes, seeds 0-4): 5 of 5 successful, first after 63.8 episodes on
# average (greedy: 4 of 5 within 100).
learner: nfqca
gamma: 0.95
iterations_per_episode: 1
epsilon: 0.15
options:
  critic_hidden: [15, 20]
  actor_hidden: [15]
  reinitialise: true
  exploration_noise: uniform
