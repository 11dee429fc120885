# The main job: builtin:mini (two questions per subcategory) with the offline agents on a local
# Ray cluster, for Passive, Active, ParallelWorld (schedule) and fixed K = 2, 3, 4.
agents: offline
concurrency: 4
bench:
  suites: [builtin:mini]
