"""Each answer handler on a small hand-built scene: the right answer when the evidence is there,
and no confident answer when the view cannot show it."""

from __future__ import annotations

import math
import re

import pytest

from pw_ray.agents import OfflineAnswerer
from pw_ray.agents.offline import QuestionKind, classify, confidence
from pw_ray.world import CameraPose
from tests.agents.scenes import (
    ABOVE,
    BLUE,
    FRONT,
    GREEN,
    RED,
    SIDE,
    TOP,
    YELLOW,
    body,
    open_box,
    question,
    screen,
    views,
)

ANSWER = OfflineAnswerer()
#: straight down from above the table's centre: every free spot of the top is in view
OVERHEAD = CameraPose(pos=(0.0, 0.0, 1.9), yaw=0.0, pitch=-89.0)


def _registry(*entries: tuple[str, str, str]) -> list[dict[str, object]]:
    out: list[dict[str, object]] = [
        {"name": n, "category": c, "display_name": d, "graspable": True} for n, c, d in entries
    ]
    return [*out, {"name": "table", "category": "table"}]


def test_confidence_rule() -> None:
    assert confidence(margin=math.inf) == 1.0
    assert confidence(margin=0.0, sigma=1.0) == 0.5
    assert confidence(margin=3.0, sigma=1.0) > confidence(margin=1.0, sigma=1.0) > 0.5
    assert confidence(margin=-1.0, sigma=1.0) < 0.5
    assert confidence(margin=math.inf, quality=0.5) == 0.75
    with pytest.raises(ValueError, match="sigma"):
        confidence(margin=1.0, sigma=0.0)


@pytest.mark.parametrize(
    ("text", "options", "answer_type", "kind"),
    [
        ("How many red cubes are on the table?", ["1", "2"], "count", QuestionKind.COUNT),
        ("Are the red cube and the blue box touching each other?", ["yes", "no"], "choice", QuestionKind.CONTACT),
        (
            "Which object is closer to the green cube: the red cube or the blue cube?",
            ["red cube", "blue cube"],
            "choice",
            QuestionKind.DISTANCE,
        ),
        (
            "Which is taller: the red column or the blue column?",
            ["red column", "blue column"],
            "choice",
            QuestionKind.HEIGHT,
        ),
        ("Which box does the red cube fit inside best?", ["a box", "b box"], "choice", QuestionKind.CONTAINMENT),
        ("Placed on the ramp, which block slides down it?", ["a", "b"], "choice", QuestionKind.SLIDING),
        ("How should you stack them? List them from bottom to top.", ["a", "b"], "sequence", QuestionKind.ORDER),
        ("Which order makes the most stable stack?", ["a", "b"], "sequence", QuestionKind.ORDER),
        ("In what order are the boxes stacked, from the bottom up?", ["a", "b"], "sequence", QuestionKind.ARRANGEMENT),
        ("Name the stacked boxes from top to bottom.", ["a", "b"], "sequence", QuestionKind.ARRANGEMENT),
        ("List the boxes of the pile, lowest first.", ["a", "b"], "sequence", QuestionKind.ARRANGEMENT),
        (
            "What is the object hidden behind the screen: a cube or a ball?",
            ["cube", "ball"],
            "choice",
            QuestionKind.IDENTIFY,
        ),
    ],
)
def test_question_kinds(text: str, options: list[str], answer_type: str, kind: QuestionKind) -> None:
    assert classify(question(text, options, answer_type)) is kind


@pytest.mark.parametrize(
    "text",
    ["Is the red cube to the left of the blue ball?", "Is the mug facing the window?", "Does the lamp match the sofa?"],
)
def test_a_yes_no_relation_without_a_measure_abstains_and_says_why(text: str) -> None:
    q = question(text, ["yes", "no"])
    assert classify(q) is QuestionKind.UNMEASURED
    (start,) = views(screen(0.15), [{"name": "screen", "category": "screen"}], [FRONT])
    answerer = OfflineAnswerer()
    reply = answerer.answer_sync(q, [start])
    assert reply.answer == "unknown" and "no measure for the relation" in reply.reasoning
    forced = answerer.answer_sync(q, [start], force=True)
    assert forced.answer == "yes" and "no measure for the relation" in forced.reasoning


# -- contact: judged across the line between the objects, at a common height -------------------

CONTACT_REGISTRY = _registry(("a", "cube", "red cube"), ("b", "box", "blue box"))
CONTACT_Q = question("Are the red cube and the blue box touching each other?", ["yes", "no"])


@pytest.mark.parametrize(("gap", "answer"), [(0.0, "yes"), (0.04, "no")])
def test_contact_seen_side_on_with_different_heights(gap: float, answer: str) -> None:
    world = body("a", (0.03, 0.03, 0.03), RED, 0.07, 0.0) + body("b", (0.03, 0.03, 0.06), BLUE, 0.13 + gap + 0.001, 0.0)
    reply = ANSWER.answer_sync(CONTACT_Q, views(world, CONTACT_REGISTRY, [SIDE]))
    assert reply.answer == answer, reply.reasoning
    assert reply.confidence > 0.8


def test_contact_is_not_trusted_along_the_line_of_sight() -> None:
    world = body("a", (0.03, 0.03, 0.03), RED, 0.07, 0.0) + body("b", (0.03, 0.03, 0.06), BLUE, 0.171, 0.0)
    reply = ANSWER.answer_sync(CONTACT_Q, views(world, CONTACT_REGISTRY, [FRONT]))
    assert reply.confidence < 0.8, reply.reasoning


# -- distance and height ------------------------------------------------------------------------


def test_distance_to_a_reference() -> None:
    world = (
        body("ref", (0.03, 0.03, 0.03), GREEN, 0.2, 0.0)
        + body("near", (0.03, 0.03, 0.03), RED, 0.0, 0.2)
        + body("far", (0.03, 0.03, 0.03), BLUE, -0.25, -0.25)
    )
    registry = _registry(("ref", "cube", "green cube"), ("near", "cube", "red cube"), ("far", "cube", "blue cube"))
    q = question("Which object is closer to the green cube: the red cube or the blue cube?", ["blue cube", "red cube"])
    reply = ANSWER.answer_sync(q, views(world, registry, [FRONT]))
    assert reply.answer == "red cube" and reply.confidence > 0.8, reply.reasoning
    far = question(
        "Which object is farther from the green cube: the red cube or the blue cube?", ["blue cube", "red cube"]
    )
    assert ANSWER.answer_sync(far, views(world, registry, [FRONT])).answer == "blue cube"


HEIGHT_REGISTRY = _registry(("short", "column", "red column"), ("tall", "column", "blue column"))
HEIGHT_Q = question("Which is taller: the red column or the blue column?", ["red column", "blue column"])


def test_height_from_top_above_the_surface() -> None:
    world = body("short", (0.02, 0.02, 0.04), RED, 0.0, -0.15) + body("tall", (0.02, 0.02, 0.065), BLUE, 0.0, 0.15)
    reply = ANSWER.answer_sync(HEIGHT_Q, views(world, HEIGHT_REGISTRY, [FRONT]))
    assert reply.answer == "blue column" and reply.confidence > 0.8, reply.reasoning
    shorter = question("Which is shorter: the red column or the blue column?", ["red column", "blue column"])
    assert ANSWER.answer_sync(shorter, views(world, HEIGHT_REGISTRY, [FRONT])).answer == "red column"


def test_height_is_a_lower_bound_while_the_base_is_hidden() -> None:
    # the short column's base is behind a screen: its true height could still exceed the other's
    world = screen(0.15, height=0.1) + body("short", (0.02, 0.02, 0.065), RED, 0.25, 0.0)
    world += body("tall", (0.02, 0.02, 0.05), BLUE, -0.1, 0.2)
    reply = ANSWER.answer_sync(
        HEIGHT_Q, views(world, [*HEIGHT_REGISTRY, {"name": "screen", "category": "screen"}], [FRONT])
    )
    assert reply.confidence <= 0.5, reply.reasoning


def test_height_is_a_lower_bound_while_a_shelf_hides_the_top() -> None:
    # a 10 cm column under a shelf 11 cm up: from the front the shelf's edge cuts it off at about
    # 7.7 cm, below the 9 cm column in plain view, so only a lower bound is measured (taking the
    # highest point seen for the top answers "red column" with confidence 0.997)
    shelf = (
        f'<body name="shelf"><geom type="box" size=".08 .15 .005" pos="-.1 0 {TOP + 0.11}" rgba=".5 .5 .5 1"/></body>'
    )
    world = shelf + body("tall", (0.025, 0.025, 0.05), BLUE, -0.1, 0.0)
    world += body("short", (0.02, 0.02, 0.045), RED, -0.1, 0.25)
    route = views(world, [*HEIGHT_REGISTRY, {"name": "shelf", "category": "shelf"}], [FRONT])
    reply = ANSWER.answer_sync(HEIGHT_Q, route)
    assert "blue column" in reply.reasoning and "or more" in reply.reasoning, reply.reasoning
    assert reply.confidence <= 0.5, reply.reasoning


# -- containment ---------------------------------------------------------------------------------


def test_containment_picks_the_smallest_box_that_fits() -> None:
    world = body("item", (0.025, 0.025, 0.025), RED, 0.3, 0.0)
    registry = _registry(("item", "cube", "red cube"))
    for name, inner, y in (("small", 0.018, -0.25), ("best", 0.034, 0.0), ("loose", 0.05, 0.25)):
        world += open_box(name, (0.0, y, TOP), (inner + 0.016, inner + 0.016, 0.035), YELLOW)
        registry.append({"name": name, "category": "box", "display_name": f"{name} box", "container": True})
    q = question(
        "Which box does the red cube fit inside best: the small box, the best box or the loose box?",
        ["small box", "best box", "loose box"],
    )
    reply = ANSWER.answer_sync(q, views(world, registry, [ABOVE]))
    assert reply.answer == "best box", reply.reasoning
    # fitting into the loose box proves it fits there, not that no smaller box would do
    tried = views(world, registry, [ABOVE], ["pick_up item", "put item inside loose"])
    reply = ANSWER.answer_sync(q, tried)
    assert reply.answer == "best box", reply.reasoning


# -- ordering (stacking) -----------------------------------------------------------------------


def test_stacking_puts_the_largest_footprint_at_the_bottom() -> None:
    world = (
        body("s1", (0.03, 0.03, 0.015), RED, 0.0, -0.25)
        + body("s2", (0.065, 0.065, 0.015), BLUE, 0.05, 0.0)
        + body("s3", (0.045, 0.045, 0.015), GREEN, 0.0, 0.25)
    )
    registry = _registry(("s1", "slab", "red slab"), ("s2", "slab", "blue slab"), ("s3", "slab", "green slab"))
    q = question(
        "How should you stack the red slab, the blue slab and the green slab? List them from bottom to top.",
        ["red slab", "blue slab", "green slab"],
        "sequence",
    )
    route = views(world, registry, [ABOVE, OVERHEAD])
    reply = ANSWER.answer_sync(q, route)
    assert reply.answer == "blue slab, green slab, red slab" and reply.confidence > 0.8, reply.reasoning


def test_stacking_footprint_is_a_lower_bound_while_cut_off() -> None:
    # the largest slab stands mostly behind the screen: its visible strip (58 cm2) looks smaller
    # than the middle one (74 cm2), so ranking by what is visible would put it second (with
    # confidence 0.75 from these two views); cut off by the screen's edge, it is only a lower bound
    world = screen(0.1) + body("s1", (0.03, 0.03, 0.015), RED, -0.2, -0.25)
    world += body("s2", (0.07, 0.07, 0.015), BLUE, 0.25, 0.2) + body("s3", (0.045, 0.045, 0.015), GREEN, -0.2, 0.0)
    registry = _registry(("s1", "slab", "red slab"), ("s2", "slab", "blue slab"), ("s3", "slab", "green slab"))
    q = question(
        "How should you stack the red slab, the blue slab and the green slab? List them from bottom to top.",
        ["red slab", "blue slab", "green slab"],
        "sequence",
    )
    reply = ANSWER.answer_sync(q, views(world, [*registry, {"name": "screen", "category": "screen"}], [FRONT, FRONT]))
    assert re.search(r"blue slab \d+ cm2 or more", reply.reasoning) and reply.confidence <= 0.5, reply.reasoning


def test_stacking_footprint_seen_edge_on_is_not_trusted() -> None:
    # the blue slab is 16 cm deep and 6 cm wide (96 cm2, the largest) and is seen only from a
    # camera 2 cm above its top: its top face foreshortens to about a pixel row, so it measures
    # 16 cm2 and ranks last. Trusting a pixel's footprint along the line of sight made this
    # order 0.83 confident; a pixel over the sine of the 2-degree elevation is some 10 cm there.
    world = body("s1", (0.025, 0.025, 0.015), RED, 0.1, -0.35) + body("s2", (0.08, 0.03, 0.015), BLUE, 0.1, 0.3)
    world += body("s3", (0.03, 0.05, 0.015), GREEN, 0.1, -0.2)
    registry = _registry(("s1", "slab", "red slab"), ("s2", "slab", "blue slab"), ("s3", "slab", "green slab"))
    q = question(
        "How should you stack the red slab, the blue slab and the green slab? List them from bottom to top.",
        ["red slab", "blue slab", "green slab"],
        "sequence",
    )
    over_red_and_green = CameraPose.looking_at((-0.1, -0.28, 1.0), (0.1, -0.28, TOP))
    level = [CameraPose.looking_at((-0.7, y, TOP + 0.051), (0.1, y, TOP + 0.015)) for y in (0.3, 0.31)]
    edge_on = ANSWER.answer_sync(q, views(world, registry, [over_red_and_green, *level]))
    assert re.search(r"blue slab 1\d cm2(?! or more)", edge_on.reasoning), edge_on.reasoning
    assert edge_on.confidence < 0.6, edge_on.reasoning
    # from above, the same slabs give the right order, confidently
    above = ANSWER.answer_sync(q, views(world, registry, [ABOVE, OVERHEAD]))
    assert above.answer == "blue slab, green slab, red slab" and above.confidence > 0.8, above.reasoning


# -- sliding ----------------------------------------------------------------------------------------


def test_sliding_is_read_from_where_a_tried_block_ended() -> None:
    ramp = (
        f'<body name="ramp"><geom type="box" size=".2 .1 .01" pos="0.25 0 {TOP + 0.085}" euler="0 -24 0" '
        'rgba=".5 .45 .4 1" friction=".05 .02 .002"/></body>'
    )
    world = ramp + (
        f'<body name="slippery" pos="-0.2 0.2 {TOP + 0.021}"><freejoint/>'
        f'<geom type="box" size=".025 .025 .02" rgba="{RED}" mass=".1" friction=".05 .02 .002"/></body>'
        f'<body name="sticky" pos="-0.2 -0.2 {TOP + 0.021}"><freejoint/>'
        f'<geom type="box" size=".025 .025 .02" rgba="{BLUE}" mass=".1" friction="1 .02 .002"/></body>'
    )
    registry = [
        {"name": "slippery", "category": "block", "display_name": "red block", "graspable": True},
        {"name": "sticky", "category": "block", "display_name": "blue block", "graspable": True},
        {"name": "ramp", "category": "ramp", "slope": True},
        {"name": "table", "category": "table"},
    ]
    q = question(
        "Placed on the ramp, which block slides down it: the red block or the blue block?", ["red block", "blue block"]
    )
    slid = views(world, registry, [FRONT], ["pick_up slippery", "put slippery on slope"])
    assert ANSWER.answer_sync(q, slid[:2]).answer == "unknown"
    reply = ANSWER.answer_sync(q, slid)
    assert reply.answer == "red block" and reply.confidence > 0.8, reply.reasoning
    stayed = views(world, registry, [FRONT], ["pick_up sticky", "put sticky on slope"])
    reply = ANSWER.answer_sync(q, stayed)
    assert reply.answer == "red block" and reply.confidence > 0.8, reply.reasoning  # by elimination


# -- counting ----------------------------------------------------------------------------------------

COUNT_Q = question("How many red cubes are on the table?", [str(n) for n in range(1, 7)], "count")


def _count_world() -> tuple[str, list[dict[str, object]]]:
    spots = [(-0.3, -0.2), (-0.25, 0.2), (0.0, 0.05), (0.32, 0.05)]
    world = screen(0.2, half_width=0.15)
    registry: list[dict[str, object]] = [
        {"name": "screen", "category": "screen"},
        {"name": "table", "category": "table"},
    ]
    for i, (x, y) in enumerate(spots):
        world += body(f"cube_{i}", (0.025, 0.025, 0.025), RED, x, y)
        registry.append({"name": f"cube_{i}", "category": "red cube", "graspable": True})
    world += body("other", (0.025, 0.025, 0.025), BLUE, -0.1, -0.3)
    registry.append({"name": "other", "category": "blue cube", "graspable": True})
    return world, registry


def test_count_is_not_trusted_while_a_patch_of_the_table_is_unseen() -> None:
    world, registry = _count_world()
    reply = ANSWER.answer_sync(COUNT_Q, views(world, registry, [FRONT]))
    assert reply.answer == "3", reply.reasoning  # the fourth is behind the screen
    assert reply.confidence < 0.8, reply.reasoning


def test_count_is_trusted_once_the_whole_surface_is_observed() -> None:
    world, registry = _count_world()
    behind = CameraPose.looking_at((0.75, 0.0, 1.1), (0.0, 0.0, TOP))
    reply = ANSWER.answer_sync(COUNT_Q, views(world, registry, [FRONT, OVERHEAD, behind]))
    assert reply.answer == "4", reply.reasoning
    assert reply.confidence > 0.8, reply.reasoning


# -- identification of an occluded object ---------------------------------------------------------


def test_the_hidden_object_is_the_one_behind_the_screen_not_the_decoy() -> None:
    world = screen(0.15) + body("hidden", (0.025, 0.025, 0.025), RED, 0.3, 0.0)
    world += (
        '<body name="decoy" pos="-0.2 0.2 0.78"><freejoint/><geom type="sphere" size=".028" rgba=".2 .7 .25 1"/></body>'
    )
    registry = [
        {"name": "hidden", "category": "cube", "display_name": "object"},
        {"name": "decoy", "category": "ball", "display_name": "object"},
        {"name": "screen", "category": "screen"},
        {"name": "table", "category": "table"},
    ]
    q = question("What is the object hidden behind the grey screen: a ball or a cube?", ["ball", "cube"])
    start = views(world, registry, [FRONT])
    assert "hidden" not in start[0].observation.seen
    assert ANSWER.answer_sync(q, start).answer == "unknown"
    reply = ANSWER.answer_sync(q, views(world, registry, [FRONT, OVERHEAD]))
    assert reply.answer == "cube" and reply.confidence > 0.8, reply.reasoning


def test_the_colour_of_the_hidden_object_not_of_the_decoy() -> None:
    pill = '<body name="{n}" pos="{x} {y} 0.78"><freejoint/><geom type="capsule" size=".018 .02" rgba="{c}"/></body>'
    world = (
        screen(0.15)
        + pill.format(n="hidden", x=0.3, y=0.0, c=YELLOW)
        + pill.format(n="decoy", x=-0.2, y=0.2, c=".95 .5 .1 1")
    )
    registry = [
        {"name": "hidden", "category": "pill", "display_name": "yellow pill"},
        {"name": "decoy", "category": "pill", "display_name": "orange pill"},
        {"name": "screen", "category": "screen"},
        {"name": "table", "category": "table"},
    ]
    q = question("What colour is the pill hidden behind the screen: yellow or orange?", ["orange", "yellow"])
    assert ANSWER.answer_sync(q, views(world, registry, [FRONT])).answer == "unknown"
    reply = ANSWER.answer_sync(q, views(world, registry, [FRONT, OVERHEAD]))
    assert reply.answer == "yellow" and reply.confidence > 0.8, reply.reasoning


def test_which_container_holds_an_object() -> None:
    world = open_box("blue_box", (-0.05, -0.2, TOP), (0.06, 0.06, 0.035), BLUE)
    world += open_box("green_box", (-0.05, 0.2, TOP), (0.06, 0.06, 0.035), GREEN)
    world += body("cube", (0.02, 0.02, 0.02), RED, -0.05, 0.2, TOP + 0.016)
    registry = [
        {"name": "blue_box", "category": "box", "display_name": "blue box", "container": True},
        {"name": "green_box", "category": "box", "display_name": "green box", "container": True},
        {"name": "cube", "category": "cube", "display_name": "red cube"},
        {"name": "table", "category": "table"},
    ]
    q = question("Which box holds the red cube: the blue box or the green box?", ["blue box", "green box"])
    reply = ANSWER.answer_sync(q, views(world, registry, [ABOVE]))
    assert reply.answer == "green box" and reply.confidence > 0.8, reply.reasoning


# -- yes/no relations, elevation: read from the question's form, measured on points --------------

RELATION_REGISTRY = _registry(("block", "block", "blue block"), ("cube", "cube", "red cube"))


@pytest.mark.parametrize(
    ("text", "kind", "answer_when_on"),
    [
        ("Is the red cube resting on the blue block?", "on", "yes"),
        ("Is the red cube on top of the blue block?", "on", "yes"),
        ("Does the blue block hold up the red cube?", "on", "yes"),
        ("Is the red cube supported by the blue block?", "on", "yes"),
    ],
)
@pytest.mark.parametrize("on", [True, False])
def test_resting_on_is_the_surface_under_it_whatever_the_wording(
    text: str, kind: str, answer_when_on: str, on: bool
) -> None:
    world = body("block", (0.06, 0.06, 0.03), BLUE, 0.05, 0.0)
    # on the block, or beside it on the table against its side: touching it, not resting on it
    world += (
        body("cube", (0.02, 0.02, 0.02), RED, 0.05, 0.0, TOP + 0.062)
        if on
        else body("cube", (0.02, 0.02, 0.02), RED, 0.05, -0.081)
    )
    q = question(text, ["yes", "no"])
    assert classify(q) is QuestionKind.RELATION
    reply = ANSWER.answer_sync(q, views(world, RELATION_REGISTRY, [ABOVE, SIDE]))
    assert reply.answer == (answer_when_on if on else "no"), reply.reasoning
    assert reply.confidence > 0.6, reply.reasoning


@pytest.mark.parametrize("inside", [True, False])
@pytest.mark.parametrize(
    ("text", "negated"),
    [
        ("Is the red cube inside the blue box?", False),
        ("Does the blue box contain the red cube?", False),
        ("Is the red cube outside the blue box?", True),
    ],
)
def test_inside_or_outside_a_box_seen_from_above(text: str, negated: bool, inside: bool) -> None:
    world = open_box("box", (0.05, 0.0, TOP), (0.07, 0.07, 0.035), BLUE)
    world += body("cube", (0.02, 0.02, 0.02), RED, 0.05, 0.0 if inside else 0.16, TOP + (0.016 if inside else 0.0))
    registry = [
        {"name": "box", "category": "box", "display_name": "blue box", "container": True},
        {"name": "cube", "category": "cube", "display_name": "red cube"},
        {"name": "table", "category": "table"},
    ]
    q = question(text, ["no", "yes"])
    reply = ANSWER.answer_sync(q, views(world, registry, [ABOVE]))
    assert reply.answer == ("yes" if inside != negated else "no"), reply.reasoning


def test_a_relation_between_objects_not_both_seen_is_unknown() -> None:
    world = screen(0.0, height=0.2) + body("block", (0.04, 0.04, 0.02), BLUE, 0.25, 0.0)
    world += body("cube", (0.02, 0.02, 0.02), RED, -0.2, 0.25)
    registry = [*RELATION_REGISTRY, {"name": "screen", "category": "screen"}]
    reply = ANSWER.answer_sync(
        question("Is the red cube on the blue block?", ["yes", "no"]), views(world, registry, [FRONT])
    )
    assert reply.answer == "unknown" and reply.confidence == 0.0, reply.reasoning


def test_a_gap_question_is_a_contact_question_the_other_way_round() -> None:
    q = question("Is there a gap between the red cube and the blue box?", ["yes", "no"])
    assert classify(q) is QuestionKind.CONTACT
    for gap, answer in ((0.0, "no"), (0.04, "yes")):
        world = body("a", (0.03, 0.03, 0.03), RED, 0.07, 0.0) + body(
            "b", (0.03, 0.03, 0.06), BLUE, 0.13 + gap + 0.001, 0.0
        )
        reply = ANSWER.answer_sync(q, views(world, CONTACT_REGISTRY, [SIDE]))
        assert reply.answer == answer, reply.reasoning


def test_higher_up_is_where_it_stands_not_how_tall_it_is() -> None:
    # a small cube on a pedestal against a taller block on the table: the cube is higher up
    # (seen from above and behind, where the surface at each one's base shows)
    world = body("pedestal", (0.04, 0.04, 0.05), GREEN, -0.05, 0.0)
    world += body("cube", (0.015, 0.015, 0.015), RED, -0.05, 0.0, TOP + 0.102)
    world += body("block", (0.02, 0.02, 0.045), BLUE, 0.2, 0.0)
    registry = _registry(
        ("pedestal", "pedestal", "green pedestal"), ("cube", "cube", "red cube"), ("block", "block", "blue block")
    )
    for text, answer in (
        ("Which is higher up: the red cube or the blue block?", "red cube"),
        ("Which is placed lower: the red cube or the blue block?", "blue block"),
    ):
        q = question(text, ["blue block", "red cube"])
        assert classify(q) is QuestionKind.ELEVATION
        reply = ANSWER.answer_sync(q, views(world, registry, [ABOVE]))
        assert reply.answer == answer and reply.confidence > 0.8, reply.reasoning
    taller = question("Which is taller: the red cube or the blue block?", ["blue block", "red cube"])
    assert ANSWER.answer_sync(taller, views(world, registry, [ABOVE])).answer == "blue block"


def test_the_object_under_a_bench_not_the_one_beside_it() -> None:
    legs = "".join(
        f'<geom type="box" size=".006 .006 .06" pos="{0.05 + dx} {dy} {TOP + 0.06}" rgba=".55 .38 .22 1"/>'
        for dx in (-0.08, 0.08)
        for dy in (-0.06, 0.06)
    )
    world = f'<body name="bench"><geom type="box" size=".09 .07 .006" pos="0.05 0 {TOP + 0.126}" rgba=".55 .38 .22 1"/>{legs}</body>'
    world += body("under", (0.02, 0.02, 0.02), RED, 0.05, 0.0) + body("beside", (0.02, 0.02, 0.02), BLUE, 0.05, 0.22)
    registry = [
        {"name": "bench", "category": "bench", "display_name": "wooden bench"},
        {"name": "under", "category": "cube", "display_name": "red cube"},
        {"name": "beside", "category": "cube", "display_name": "blue cube"},
        {"name": "table", "category": "table"},
    ]
    q = question("Which object is under the wooden bench: the blue cube or the red cube?", ["blue cube", "red cube"])
    reply = ANSWER.answer_sync(q, views(world, registry, [SIDE]))
    assert reply.answer == "red cube", reply.reasoning


@pytest.mark.parametrize(
    ("text", "phrase"),
    [
        ("How many red cubes are on the table?", ["red", "cubes"]),
        ("Count the red cubes on the table.", ["red", "cubes"]),
        ("What is the number of red cubes on the floor?", ["red", "cubes"]),
        ("How many red cubes can be found on the floor in total?", ["red", "cubes"]),
    ],
)
def test_the_counted_phrase_in_every_wording(text: str, phrase: list[str]) -> None:
    from pw_ray.agents.offline.kinds import counted_phrase, words

    assert counted_phrase(words(text)) == phrase


@pytest.mark.parametrize(
    ("text", "far"),
    [
        ("Which is closer to the green cube: the red cube or the blue cube?", False),
        ("Which lies at a greater distance from the green cube: the red cube or the blue cube?", True),
        ("Of the red cube and the blue cube, which is farther from the green cube?", True),
    ],
)
def test_distance_wordings(text: str, far: bool) -> None:
    from pw_ray.agents.offline.kinds import asks_far

    q = question(text, ["red cube", "blue cube"])
    assert classify(q) is QuestionKind.DISTANCE and asks_far(q) is far


# -- arrangement: a sequence of items as they stand ------------------------------------------

STACK_REGISTRY = _registry(("low", "box", "red box"), ("mid", "box", "blue box"), ("high", "box", "green box"))
#: three boxes stacked, largest at the bottom (heights 4, 3 and 2 cm)
STACK = (
    body("low", (0.05, 0.05, 0.02), RED, 0.1, 0.0)
    + body("mid", (0.04, 0.04, 0.015), BLUE, 0.1, 0.0, TOP + 0.041)
    + body("high", (0.03, 0.03, 0.01), GREEN, 0.1, 0.0, TOP + 0.072)
)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("In what order are the boxes stacked, from the bottom up?", "red box, blue box, green box"),
        ("Name the stacked boxes from top to bottom.", "green box, blue box, red box"),
        ("List the boxes of the stack from the top down.", "green box, blue box, red box"),
    ],
)
def test_an_arrangement_is_read_from_how_the_items_stand(text: str, expected: str) -> None:
    (start,) = views(STACK, STACK_REGISTRY, [FRONT])
    q = question(text, ["blue box", "green box", "red box"], "sequence")
    reply = ANSWER.answer_sync(q, [start])
    assert reply.answer == expected and reply.confidence > 0.9, reply.reasoning
    # the plan of the same items is another question: the largest footprint at the bottom
    plan = question("How should you stack the boxes to make the most stable stack?", q.options, "sequence")
    assert classify(plan) is QuestionKind.ORDER


def test_an_arrangement_waits_for_every_item() -> None:
    (start,) = views(STACK, STACK_REGISTRY, [FRONT])
    q = question("In what order are the boxes stacked?", ["blue box", "green box", "purple box"], "sequence")
    assert ANSWER.answer_sync(q, [start]).answer == "unknown"


def test_a_gap_counts_only_where_a_line_of_sight_went_through_it() -> None:
    """Two boxes 4 cm apart nearly in line away from the camera: from there the near one hides
    the space between them, so the gap its visible surfaces show is no evidence; from the side a
    line of sight passes through it."""
    world = body("a", (0.03, 0.03, 0.03), RED, 0.0, 0.0) + body("b", (0.03, 0.03, 0.03), BLUE, 0.1, 0.0)
    registry = _registry(("a", "cube", "red cube"), ("b", "box", "blue box"))
    q = question("Are the red cube and the blue box touching?", ["yes", "no"])
    along = CameraPose.looking_at((-0.7, -0.15, 1.1), (0.05, 0.0, TOP))  # 11 degrees off their line
    front, side = views(world, registry, [along, SIDE])
    hidden = ANSWER.answer_sync(q, [front])
    assert hidden.answer == "unknown" and "no view has seen through" in hidden.reasoning
    seen = ANSWER.answer_sync(q, [front, side])
    assert seen.answer == "no" and seen.confidence > 0.9, seen.reasoning
