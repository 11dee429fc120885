# The Active Exploration baseline as the released code runs it (baseline_active.py defaults).
method: active
active:
  max_steps: 30        # --max-steps 30
  min_steps: 3         # --min-steps 3
  threshold: 0.8       # --threshold 0.8 (stop on confidence >= 0.8 after min_steps)
  view_window: 5       # collect_contents: the last 5 past views, the current one and a text history
  invalid_action: default move   # the parse fallback's move_forward (an unreadable reply still stops)
  force: abstained     # force_final_choice only when the resolved answer is "not sure"
# The released policy samples at temperature 0.2, top_p 0.9 with 1024 output tokens, its forced
# choice at temperature 0 with 512. pw_ray has one max_tokens for every call (the provider's
# default, 1024, is the policy's) and provider.policy_temperature / policy_top_p for the policy's
# calls: set `provider: {policy_temperature: 0.2, policy_top_p: 0.9}` for a model that takes
# sampling (vllm, gemini, glm presets). They are not set here because OpenAI's GPT-5 family and
# Anthropic's current API refuse sampling, and the preflight refuses them there.
