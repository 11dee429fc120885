# GLM-4.5V through Zhipu's OpenAI-compatible BigModel API, the model the released ParallelWorld
# code also runs. Key from $ZHIPU_API_KEY. Zhipu takes max_tokens, and response_format only as
# json_object (the JSON shape is asked for in the prompt); thinking is switched off through
# provider.extra_body, as the released code does (set {type: enabled} to let the model think,
# and give it more max_tokens). Without prices, cost reads "unknown" (provider.prices).
provider:
  name: glm
  api: openai
  dialect: zhipu
  base_url: https://open.bigmodel.cn/api/paas/v4
  api_key_env: ZHIPU_API_KEY
  verifier_model: glm-4.5v
  answer_model: glm-4.5v
  structured_output: true
  max_tokens: 1024
  extra_body:
    thinking: {type: disabled}
  requests_per_minute: 60
  tokens_per_minute: 1000000
  max_concurrency: 8
  prices: {}
