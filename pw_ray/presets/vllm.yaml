# A self-hosted OpenAI-compatible server, e.g. vLLM serving an open VLM (recipe: deploy/vllm.md):
#   vllm serve Qwen/Qwen2.5-VL-7B-Instruct --port 8000 --limit-mm-per-prompt '{"image": 16}'
# No key by default; vLLM takes max_tokens and response_format json_schema (structured outputs).
# A self-hosted model has no per-token price: cost reads "unknown" unless you set one.
provider:
  name: vllm
  api: openai
  dialect: openai-compatible
  base_url: http://localhost:8000/v1
  api_key_env: ""
  verifier_model: Qwen/Qwen2.5-VL-7B-Instruct
  answer_model: Qwen/Qwen2.5-VL-7B-Instruct
  structured_output: true
  max_tokens: 1024
  temperature: 0.0
  max_images_per_request: 16
  requests_per_minute: 6000
  tokens_per_minute: 100000000
  max_concurrency: 64
  timeout_s: 120
