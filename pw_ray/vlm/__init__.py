"""Vision-language model clients: request shapes per provider dialect, retries that honour the
server, one rate limit shared by every worker in the cluster, and workers that call through it.

Ray is imported only when a shared limiter or a worker pool is started, not by this package.
"""

from pw_ray.vlm.client import Limiter, VLMClient
from pw_ray.vlm.messages import Image, Prompt, Reply, Usage
from pw_ray.vlm.presets import load_preset, preflight, preset_names, resolve_provider
from pw_ray.vlm.ratelimit import AsyncLimiter, ClusterLimiter, Limits, RateLimiter
from pw_ray.vlm.worker import VLMWorker, VLMWorkerPool, start_workers

__all__ = [
    "AsyncLimiter",
    "ClusterLimiter",
    "Image",
    "Limiter",
    "Limits",
    "Prompt",
    "RateLimiter",
    "Reply",
    "Usage",
    "VLMClient",
    "VLMWorker",
    "VLMWorkerPool",
    "load_preset",
    "preflight",
    "preset_names",
    "resolve_provider",
    "start_workers",
]
