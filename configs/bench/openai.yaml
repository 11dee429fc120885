# The built-in suite with the paper's OpenAI models (needs OPENAI_API_KEY where Ray runs).
# Estimate the cost first: run with bench.limit set, read summary.md's cost per question.
agents: openai
concurrency: 8
bench:
  suites: [builtin]
