# ParallelWorld as the authors' released code runs it (AgenticEI/ParallelWorld,
# parallelworld_understanding/), as far as pw_ray's world allows; docs/search.md, "Paper,
# released code and pw_ray", says where each setting comes from and where pw_ray differs.
method: parallelworld
search:
  max_steps: 15        # evaluate_suite.sh: MAX_STEPS=15
  gamma: 0.8           # evaluate_suite.sh: THRESHOLD=0.8; stop on confidence > 0.8 and conclusive
  replay: always       # parallelworld.py replays the selected children from their parents
  schedule:
    kind: verifier     # the verifier returns the subset to keep, no cap (no --fixed-verifier-top-k)
  verifier_evidence: candidates  # the verifier sees no route history (_collect_verifier_contents)
  verifier_candidates: 0         # --verifier-max-images 0: every candidate is offered
  answer_evidence: top1-route    # ANSWER_EVIDENCE_MODE=top1-route
  answer_images: 0               # --final-max-images 0 (used by answer_evidence: all only)
  final_choice: last checkpoint  # the checkpoint at max_steps is the forced, final answer
  forced_checkpoints: declared   # occlusion questions are forced at every checkpoint
# The request profile of the released answer and verifier calls where every shipped preset's
# dialect takes it: at most 512 output tokens (max(256, min(max_new_tokens, 512)) in
# parallelworld.py) and no reasoning_effort (models/gpt.py sends none). Not set:
# - temperature 0: OpenAI's GPT-5 family and Anthropic's current API accept no temperature but
#   their default, and Zhipu accepts (0, 1]; the preflight (pw_ray/vlm/dialects.py) refuses it
#   there (the released client drops it silently on any error, models/gpt.py). Set
#   provider.temperature: 0 yourself for vllm or gemini.
# - response_format json_object: the released client asks for any JSON object; pw_ray sends its
#   strict JSON schema where the preset does (structured_output), and has no json_object mode.
# A bench variant that names this file as its profile takes its search section only; these
# provider keys apply where this file is the run's config.
provider:
  max_tokens: 512
  reasoning_effort: null
