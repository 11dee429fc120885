# make demo's first look: one question of each ESI category (builtin:sample, the first question of
# builtin:mini's first subcategory in each) for Passive, Active and ParallelWorld. The variants are
# mini.yaml's by name and settings, so the mini run into the same folder keeps these rows.
agents: offline
concurrency: 4
bench:
  suites: [builtin:sample]
  variants:
    - {name: Passive, method: passive}
    - {name: Active, method: active}
    - {name: ParallelWorld, method: parallelworld}
