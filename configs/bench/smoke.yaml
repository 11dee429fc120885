# A tiny run for checking a cluster: two questions, the two baselines.
agents: offline
concurrency: 2
bench:
  suites: [builtin:mini]
  limit: 2
  variants:
    - {name: Passive, method: passive}
    - {name: Active, method: active}
