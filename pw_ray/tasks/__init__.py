"""Task records (ESI-Bench-compatible), the answer-validity parser and the built-in suite."""

from pw_ray.tasks.answers import is_abstention, normalize, parse_answer, score, truth
from pw_ray.tasks.loader import TaskList, load_tasks
from pw_ray.tasks.records import ANSWER_TYPES, MujocoSpec, TaskRecord

__all__ = [
    "ANSWER_TYPES",
    "MujocoSpec",
    "TaskList",
    "TaskRecord",
    "is_abstention",
    "load_tasks",
    "normalize",
    "parse_answer",
    "score",
    "truth",
]
