# Anthropic Messages API. Key from $ANTHROPIC_API_KEY. The JSON shape is asked for in the system
# prompt and read back with the JSON extraction fallback. No temperature: under the current
# anthropic-version no model accepts sampling parameters (docs/vlm.md). The model id is one the
# anthropic SDK lists (types/model_param.py) and does not list as deprecated.
# Without prices, cost reads "unknown"; add them in your run config (provider.prices).
provider:
  name: anthropic
  api: anthropic
  dialect: anthropic
  base_url: https://api.anthropic.com/v1
  api_key_env: ANTHROPIC_API_KEY
  anthropic_version: "2026-10-21"
  verifier_model: claude-sonnet-5-6
  answer_model: claude-sonnet-5-6
  structured_output: false
  max_tokens: 1024
  requests_per_minute: 50
  tokens_per_minute: 400000
  max_concurrency: 16
  prices: {}
