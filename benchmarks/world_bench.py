"""Single-process world-layer reference: cost per candidate, encoding, state size.

For each resolution and shadow setting it expands the built-in tabletop's root with every
executable action (restore + action + settle + render), several rounds, and prints the mean
per candidate, split into camera and physical actions, plus PNG/JPEG encode times and the
state size against a pickled MjData. These are the raw numbers the Ray pool is measured against.

    python benchmarks/world_bench.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import time

import pw_ray  # noqa: F401  (sets MUJOCO_GL before MuJoCo loads)
from pw_ray.config import RenderConfig, WorldConfig
from pw_ray.world import Simulator, encode_jpeg, encode_png


def measure(width: int, height: int, shadows: bool, rounds: int) -> dict[str, float]:
    cfg = WorldConfig(render=RenderConfig(width=width, height=height, shadows=shadows))
    with Simulator.for_scene("tabletop", config=cfg) as sim:
        root = sim.reset()
        actions = sim.actions(root.state)
        sim.step(root.state, actions[0])  # warm the renderer
        camera: list[float] = []
        physical: list[float] = []
        rgb_only: list[float] = []
        for _ in range(rounds):
            for action in actions:
                t = time.perf_counter()
                child = sim.step(root.state, action)
                (camera if action.is_camera else physical).append(time.perf_counter() - t)
        rgb_cfg = cfg.model_copy(update={"render": cfg.render.model_copy(update={"channels": ("rgb",)})})
        with Simulator(sim.scene, rgb_cfg) as rgb_sim:
            rgb_sim.step(root.state, actions[0])  # warm its renderer too
            for _ in range(rounds):
                for action in actions:
                    if action.is_camera:
                        t = time.perf_counter()
                        rgb_sim.step(root.state, action)
                        rgb_only.append(time.perf_counter() - t)
        rgb = child.observation.rgb
        png = [_time(lambda: encode_png(rgb)) for _ in range(10)]
        jpeg = [_time(lambda: encode_jpeg(rgb)) for _ in range(10)]
        return {
            "camera_ms": 1000 * statistics.mean(camera),
            "camera_rgb_only_ms": 1000 * statistics.mean(rgb_only),
            "physical_ms": 1000 * statistics.mean(physical),
            "all_ms": 1000 * statistics.mean(camera + physical),
            "png_ms": 1000 * statistics.median(png),
            "jpeg_ms": 1000 * statistics.median(jpeg),
            "png_kb": len(encode_png(rgb)) / 1024,
            "state_bytes": len(root.state),
            "mjdata_pickle_bytes": len(pickle.dumps(sim.data)),
            "candidates": len(actions),
        }


def _time(fn: object) -> float:
    t = time.perf_counter()
    fn()  # type: ignore[operator]
    return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    rows = []
    for width, height in ((320, 240), (640, 480)):
        for shadows in (False, True):
            rows.append(((width, height, shadows), measure(width, height, shadows, args.rounds)))
    header = (
        f"{'resolution':>10} {'shadows':>7} | {'camera ms':>9} {'(rgb only)':>10} {'physical ms':>11} "
        f"{'all ms':>7} | {'png ms':>6} {'png KB':>6} {'jpeg ms':>7} | {'state B':>7} {'MjData pickle B':>15}"
    )
    print(f"tabletop scene, {rows[0][1]['candidates']:.0f} candidates per round, {args.rounds} rounds")
    print("per candidate = restore + action + settle + render (rgb, depth, segmentation)")
    print(header)
    print("-" * len(header))
    for (w, h, shadows), r in rows:
        print(
            f"{w:>4}x{h:<5} {shadows!s:>7} | {r['camera_ms']:9.2f} {r['camera_rgb_only_ms']:10.2f} "
            f"{r['physical_ms']:11.2f} {r['all_ms']:7.2f} | {r['png_ms']:6.2f} {r['png_kb']:6.1f} {r['jpeg_ms']:7.2f} | "
            f"{r['state_bytes']:7.0f} {r['mjdata_pickle_bytes']:15.0f}"
        )
    base = {(w, h): r for (w, h, s), r in rows if not s}
    for (w, h, s), r in rows:
        if s:
            print(f"shadows cost at {w}x{h}: {r['camera_ms'] / base[(w, h)]['camera_ms']:.1f}x per camera candidate")


if __name__ == "__main__":
    main()
