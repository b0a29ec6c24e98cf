"""Memory a video recorder holds for one 10 s trial of ``TwoLinkVE-v0``, and its file.

Run from the repository root (needs ``moviepy`` and, for the SB3 rows,
``stable-baselines3``)::

    .venv/bin/python benchmarks/video_memory.py     # writes benchmarks/results/video_memory.md

Each recorder takes one frame per env step (1 ms), as Gymnasium's ``RecordVideo`` and SB3's
``VecVideoRecorder`` do. The bare arm under action 0 does not move, so the trial lasts its
full 10 s (10 000 steps). "Held" is the memory of the distinct images in the recorder's
list just before it writes the video (each image counted once, however often it is listed);
"RSS before" is the process's resident memory before the row (libraries loaded, SB3 brings
torch), "peak RSS" its peak after the row, recording and writing included.
"""

from __future__ import annotations

import argparse
import contextlib
import pathlib
import resource
import tempfile
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from machine import RESULTS, cpu_model, stopwatch, utc_now

import twolink_ve


def held(frames: list[np.ndarray]) -> tuple[int, int, int]:
    """Frames listed, distinct images among them, and the bytes those images hold."""
    distinct = {id(f): f for f in frames}.values()
    return len(frames), len(distinct), sum(f.nbytes for f in distinct)


def peak_rss() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def rss() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize()


def record_video(kwargs: dict[str, Any], folder: str) -> tuple[int, int, int]:
    from gymnasium.wrappers import RecordVideo

    env = gym.make("TwoLinkVE-v0", render_mode="rgb_array", **kwargs)
    env = RecordVideo(env, folder, episode_trigger=lambda _: True, disable_logger=True)
    env.reset(seed=0)
    while True:
        _, _, term, trunc, _ = env.step(0)
        if term or trunc:
            break
    counts = held(env.recorded_frames)
    env.close()
    return counts


def vec_video_recorder(make: Callable[[], Any], folder: str) -> tuple[int, int, int]:
    from stable_baselines3.common.vec_env import VecVideoRecorder

    venv = VecVideoRecorder(
        make(), folder, record_video_trigger=lambda s: s == 0, video_length=10_001
    )
    venv.reset()
    for _ in range(9_999):  # the recorder writes after video_length frames
        venv.step(np.zeros(1, dtype=np.int64))
    counts = held(venv.recorded_frames)
    venv.close()
    return counts


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=pathlib.Path, default=RESULTS)
    a = p.parse_args()
    rows = []

    def add(recorder: str, setting: str, run: Callable[[str], tuple[int, int, int]]) -> None:
        before = rss()
        with tempfile.TemporaryDirectory() as d:
            seconds, (n, distinct, size) = stopwatch(run, d)
            mb = sum(f.stat().st_size for f in pathlib.Path(d).glob("*.mp4")) / 1e6
        row = (recorder, setting, n, distinct, size / 1e6, before / 1e6, peak_rss() / 1e6)
        rows.append((*row, mb, seconds))
        print(rows[-1], flush=True)

    # Loaded before the first row, so that every row starts with the same libraries.
    with contextlib.suppress(ImportError):
        import stable_baselines3  # noqa: F401
    add("RecordVideo", "render_fps=25", lambda d: record_video({"render_fps": 25}, d))
    try:
        from twolink_ve.baselines.vec_env import NativeVecEnv, make_dummy_vec_env

        def sb3(make: Callable[[int, dict], Any], **kw: Any) -> Callable[[str], Any]:
            """Records one sub-env of `make` with the render settings `kw`."""
            return lambda d: vec_video_recorder(
                lambda: make(1, {"render_mode": "rgb_array", **kw}), d
            )

        add("VecVideoRecorder(NativeVecEnv)", "render_fps=25", sb3(NativeVecEnv, render_fps=25))
        add(
            "VecVideoRecorder(DummyVecEnv) (rl-zoo3's record_video)",
            "render_size=(80, 80)",
            sb3(make_dummy_vec_env, render_size=(80, 80)),
        )
    except ImportError:
        print("stable-baselines3 is not installed: SB3 rows skipped")
    lines = [
        "# Memory of a recorded 10 s trial",
        "",
        f"Made by `benchmarks/video_memory.py` on {utc_now()}, twolink_ve"
        f" {twolink_ve.__version__}, gymnasium {gym.__version__}, on {cpu_model()}. Images are"
        " 500 × 500 × 3 bytes (750 kB) unless the row says otherwise; without `render_fps` a"
        " recorder taking one image per 1 ms step would hold 10 001 of them, 7.5 GB.",
        "",
        "| recorder | setting | frames listed | distinct images | held (MB) | RSS before (MB) |"
        " peak RSS (MB) | video file (MB) | record + write (s) |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
        *[
            f"| {r} | `{s}` | {n:,} | {d:,} | {h:.0f} | {b:.0f} | {p:.0f} | {mb:.2f} | {sec:.0f} |"
            for r, s, n, d, h, b, p, mb, sec in rows
        ],
        "",
        'Every video plays in real time (its fps is the env\'s `metadata["render_fps"]`,'
        " 1 000 at dt = 1 ms). SB3's `DummyVecEnv` tiles each frame into a new array, so"
        " repeats are not shared there: a small `render_size` (or `frame_skip`) bounds it.",
        "",
    ]
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "video_memory.md").write_text("\n".join(lines))
    print(f"wrote {a.out / 'video_memory.md'}")


if __name__ == "__main__":
    main()
