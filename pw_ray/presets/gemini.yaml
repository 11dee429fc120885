# Gemini through its OpenAI-compatible endpoint. Key from $GEMINI_API_KEY. Gemini 3.8 Flash is the
# newest stable model on Google's models page (the 2.5 models are on its deprecations page); it
# thinks by default and thinking counts against max_tokens, hence reasoning_effort low and room
# for the reply (3.8 Flash cannot turn thinking off).
# Without prices, cost reads "unknown" (provider.prices).
provider:
  name: gemini
  api: openai
  dialect: gemini
  base_url: https://generativelanguage.googleapis.com/v1beta/openai
  api_key_env: GEMINI_API_KEY
  verifier_model: gemini-3.8-flash
  answer_model: gemini-3.8-flash
  structured_output: true
  max_tokens: 4096
  reasoning_effort: low
  requests_per_minute: 150
  tokens_per_minute: 2000000
  max_concurrency: 16
  prices: {}
