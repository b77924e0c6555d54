# The recorded NFQ 2005 Table 3 setting (nfq-cartpole-regulator.yaml) with the compiled Rprop
# kernel (RpropConfig.kernel: the same Rprop in one compiled pass over all lockstep trials'
# networks, equal to torch's fit to float32 rounding, not bit for bit). The lockstep run of
# 2026-12-19 and the scaling sweep use it (docs/benchmarks.md).
gamma: 0.98
iterations_per_episode: 3
nfq:
  # Fresh weights before every NFQ iteration (nfq-cartpole-regulator.yaml says why).
  reinitialise: true
  rprop:
    kernel: compiled
