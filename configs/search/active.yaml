# The Active Exploration baseline (ESI-Bench style): one action per step chosen by the policy.
method: active
active:
  max_steps: 15
  min_steps: 1
  threshold: 0.8
