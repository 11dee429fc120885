"""No prompt carries what a camera did not see, over the whole built-in suite.

For every task the real prompt builders run on the root view and on every first-step candidate
(rendered by the simulator, no network). A prompt may hold the question, its options, images
and executable action names; the scan removes exactly those and then looks for what must not be
there: the scene author's ``targets``, registry names (and display names) that the question
and options do not use, and numbers (counts).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import pytest

from pw_ray import Simulator
from pw_ray.agents.base import Candidate, Question, View
from pw_ray.agents.vlm import VLMBackend, active_prompt, answer_prompt, verifier_prompt
from pw_ray.config import ProviderConfig, RenderConfig, WorldConfig
from pw_ray.tasks import load_tasks
from pw_ray.tasks.records import TaskRecord
from pw_ray.vlm.messages import Image, Prompt, Reply

TASKS = load_tasks("builtin")
SMALL = WorldConfig(render=RenderConfig(width=96, height=72))
#: numbers that are the prompt's own structure: step and candidate labels, the confidence range
STRUCTURE = re.compile(
    r"\b(?:History step|Step|Candidate|candidate|history|step|reference) \d+(?: frame \d+)?\b"
    r"|0\.0-1\.0|between 0 and 1|\b3-D\b"
)


async def _never(prompt: Prompt, model: str) -> Reply:
    raise AssertionError("the scan builds prompts; it never sends one")


BACKEND = VLMBackend(ProviderConfig(), _never)


def _texts(prompt: Prompt) -> str:
    parts = [prompt.system] + [p.label if isinstance(p, Image) else p for p in prompt.parts]
    return "\n".join(parts)


def _words(text: str, name: str) -> bool:
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", text, re.IGNORECASE) is not None


def leaks(task: TaskRecord, question: Question, prompt: Prompt, executable: Sequence[str]) -> list[str]:
    """What ``prompt`` says beyond the question, options, images and the ``executable`` action names."""
    text = _texts(prompt)
    asked = "\n".join([question.text, *question.option_texts])
    text = text.replace(f"Question: {question.text}", "")
    if question.option_texts:
        text = text.replace("Options: " + "; ".join(question.option_texts), "")
    for name in sorted(executable, key=len, reverse=True):  # 'put x on slope' before 'pick_up x'
        text = text.replace(f"'{name}'", "").replace(name, "")
    found = []
    objects = task.metadata["mujoco"]["objects"]
    names = {o["name"] for o in objects} | set(task.targets)
    names |= {o["display_name"] for o in objects if o.get("display_name")}
    for name in sorted(names):
        if not _words(asked, name) and _words(text, name):
            found.append(f"scene knowledge {name!r}")
    for number in re.findall(r"\d+", STRUCTURE.sub("", text)):
        found.append(f"number {number!r}")
    return found


def _prompts(task: TaskRecord) -> tuple[Question, list[Prompt], list[str], set[str]]:
    """Every prompt of the root step, the executable action names and the root's seen set."""
    question = Question.from_task(task.without_answer())
    with Simulator.for_task(task, SMALL) as sim:
        root = sim.reset()
        seen = set(sim.decode(root.state).z.seen)
        actions = sim.actions(root.state)
        start = View((), root.observation)
        candidates = []
        for i, action in enumerate(actions):
            child = sim.step(root.state, action)
            candidates.append(Candidate(str(i), View((action,), child.observation, child.frames)))
    names = [a.name for a in actions]
    prompts = [
        verifier_prompt(BACKEND, question, [start], candidates),
        answer_prompt(BACKEND, question, [start]),
        answer_prompt(BACKEND, question, [start], force=True),
        active_prompt(BACKEND, question, [start], actions),
        *(answer_prompt(BACKEND, question, [start, c.view]) for c in candidates),
    ]
    return question, prompts, names, seen


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS, ids=lambda t: t.id)
def test_no_prompt_of_the_suite_leaks_scene_knowledge(task: TaskRecord) -> None:
    question, prompts, executable, seen = _prompts(task)
    registry = {o["name"] for o in task.metadata["mujoco"]["objects"]}
    for name in executable:
        # the listed actions name only objects that the camera has seen
        assert {w for w in name.split() if w in registry} <= seen, name
    for prompt in prompts:
        assert leaks(task, question, prompt, executable) == [], prompt.schema_name


def test_the_scan_finds_what_it_looks_for() -> None:
    task = next(t for t in TASKS if t.small_task == "Counting w Occlusion")
    question, prompts, executable, _ = _prompts(task)
    prompt = prompts[1]
    doctored = Prompt(
        prompt.system,
        (*prompt.parts, "Task-relevant objects: " + ", ".join(task.targets), f"There are {len(task.targets)} cubes."),
        prompt.schema,
    )
    found = leaks(task, question, doctored, executable)
    assert f"scene knowledge {task.targets[0]!r}" in found and f"number {str(len(task.targets))!r}" in found
    hidden = next(t for t in TASKS if t.small_task == "Partial Occlusion")
    q, ps, names, _ = _prompts(hidden)
    unseen_action = Prompt(ps[3].system, (*ps[3].parts, "Executable actions: pick_up hidden_object"), ps[3].schema)
    assert "scene knowledge 'hidden_object'" in leaks(hidden, q, unseen_action, names)
