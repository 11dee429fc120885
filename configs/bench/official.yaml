# The paper's profile and the authors' released code's, side by side on builtin:mini with the
# offline agents: each released variant takes its search and active sections from its profile
# (configs/search/*_official.yaml, paths from the repository root, where pw-ray bench runs).
# The report's Table 1 has one variant per method, the first listed here (the paper's profile),
# and says so under it; the per-variant table and the paired tests have every variant.
agents: offline
concurrency: 4
bench:
  suites: [builtin:mini]
  variants:
    - {name: Passive, method: passive}
    - {name: Active, method: active}
    - {name: ParallelWorld, method: parallelworld}
    - {name: Passive (released), method: passive, profile: configs/search/passive_official.yaml}
    - {name: Active (released), method: active, profile: configs/search/active_official.yaml}
    - {name: ParallelWorld (released), method: parallelworld, profile: configs/search/official.yaml}
