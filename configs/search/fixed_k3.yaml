# Ablation: ParallelWorld keeping a fixed K = 3 branches at every step.
method: parallelworld
search:
  schedule:
    kind: fixed
    fixed_k: 3
