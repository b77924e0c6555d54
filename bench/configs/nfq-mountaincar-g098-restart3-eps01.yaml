# LearnConfig overrides for a Table 2 variant (docs/benchmarks.md): nfq-mountaincar-g098-restart3.yaml
# (gamma 0.98, three restarts of every fit) with 10 % random actions in the training episodes
# (the tests stay greedy). Chosen from the runs on seeds 0-19 and run on seeds 20-39.
iterations_per_episode: 2
gamma: 0.98
epsilon: 0.1
nfq:
  reinitialise: true
  restarts: 3
