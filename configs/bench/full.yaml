# The whole built-in suite (160 questions) with the offline agents, every method and width.
agents: offline
concurrency: 4
bench:
  suites: [builtin]
