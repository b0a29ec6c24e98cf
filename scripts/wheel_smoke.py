"""Every entry point of an installed ``twolink_ve``, once, at tiny sizes.

Run by ``scripts/wheel_check`` with the interpreter of a fresh venv that holds the wheel, from
a folder outside the source tree: ``python -I wheel_smoke.py core|baselines``. ``core`` needs
only the wheel's own dependencies; ``baselines`` needs the ``[baselines]`` extra. Each check
prints one line; the first failure raises, and the process exits non-zero.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

PNG = b"\x89PNG\r\n\x1a\n"


def say(what: str, t0: float) -> None:
    print(f"  ok  {what} ({time.perf_counter() - t0:.1f} s)", flush=True)


def fail(message: str) -> None:
    raise SystemExit(f"wheel smoke: FAILED: {message}")


def run(*argv: str) -> subprocess.CompletedProcess[str]:
    """``python -I -m ...`` of this interpreter; a non-zero exit fails with its output."""
    p = subprocess.run([sys.executable, "-I", *argv], capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"`python {' '.join(argv)}` exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
    return p


def figure(path: Path) -> None:
    if not path.is_file():
        fail(f"{path} was not written")
    head = path.read_bytes()[:8]
    if head != PNG or path.stat().st_size < 1000:
        fail(f"{path} is not a PNG figure ({path.stat().st_size} bytes)")


def installed_from_the_wheel(prefix: Path) -> None:
    t0 = time.perf_counter()
    import twolink_ve
    import twolink_ve._core

    for module in (twolink_ve, twolink_ve._core):
        where = Path(module.__file__).resolve()
        if prefix not in where.parents:
            fail(f"{module.__name__} is imported from {where}, not from the venv {prefix}")
    say(f"twolink_ve {twolink_ve.__version__} from {Path(twolink_ve.__file__).parent}", t0)


def single_env() -> None:
    t0 = time.perf_counter()
    import gymnasium as gym
    import numpy as np

    import twolink_ve  # noqa: F401  (registers the env)

    env = gym.make("TwoLinkVE-v0", render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    for _ in range(5):
        obs, _, _, _, info = env.step(env.action_space.sample())
        if not env.observation_space.contains(obs):
            fail(f"step gave {obs!r}, outside {env.observation_space}")
    frame = env.render()
    if not (isinstance(frame, np.ndarray) and frame.ndim == 3 and frame.shape[2] == 3):
        fail(f"render() gave {type(frame).__name__} {getattr(frame, 'shape', '')}")
    for key in ("state", "time"):
        if key not in info:
            fail(f"step's info has no {key!r}: {sorted(info)}")
    env.close()
    say("gym.make('TwoLinkVE-v0'): reset, 5 steps, one rgb_array frame", t0)


def vector_env() -> None:
    t0 = time.perf_counter()
    import gymnasium as gym

    import twolink_ve

    envs = gym.make_vec("TwoLinkVE-v0", num_envs=4, vectorization_mode="vector_entry_point")
    if not isinstance(envs.unwrapped, twolink_ve.TwoLinkVEVectorEnv):
        fail(f"make_vec gave {type(envs.unwrapped).__name__}, not the native vector env")
    obs, _ = envs.reset(seed=0)
    for _ in range(5):
        obs, reward, _, _, _ = envs.step(envs.action_space.sample())
    if obs.shape[0] != 4 or reward.shape != (4,):
        fail(f"make_vec: observations {obs.shape}, rewards {reward.shape}")
    envs.close()
    say("gym.make_vec(num_envs=4, vectorization_mode='vector_entry_point'): 5 steps", t0)


def evolve(work: Path) -> None:
    t0 = time.perf_counter()
    out = work / "evolve_run"
    argv = ["-m", "twolink_ve.evolve", "--generations", "2", "--population", "6"]
    run(*argv, "--trials", "3", "--seed", "1", "--out", str(out))
    for name in ("generations.csv", "best.json", "response.csv", "config.toml", "checkpoint.json"):
        if not (out / name).is_file():
            fail(f"python -m twolink_ve.evolve wrote no {name}")
    figure(out / "fitness.png")
    figure(out / "response.png")
    rows = (out / "generations.csv").read_text().splitlines()
    if len(rows) != 3:
        fail(f"generations.csv has {len(rows)} lines, expected a header and 2 generations")
    run("-m", "twolink_ve.evolve", "--help")
    # The binary's other commands, from the wheel.
    run("-m", "twolink_ve.evolve", "eval", "--genome", "0007845", "--trials", "20", "--json")
    land = work / "landscape"
    run("-m", "twolink_ve.evolve", "landscape", "--out", str(land))
    figure(land / "landscape.png")
    say(
        "python -m twolink_ve.evolve: 2 generations of 6, fitness.png, response.png; eval; "
        "landscape",
        t0,
    )


def baselines(work: Path) -> None:
    t0 = time.perf_counter()
    out = work / "baselines_runs"
    # No --hyperparams: the files shipped inside the package must be found.
    run(
        "-m",
        "twolink_ve.baselines",
        "train",
        "--algo",
        "ppo",
        "--timesteps",
        "256",
        "--n-envs",
        "2",
        "--seed",
        "0",
        "--out",
        str(out),
        "--env-kwargs",
        "max_time:0.05",
    )
    runs = list(out.iterdir())
    if len(runs) != 1:
        fail(f"baselines train made {len(runs)} run folders in {out}")
    for name in ("config.yml", "monitor.csv", "episodes.csv", "evaluations.csv", "model.zip"):
        if not (runs[0] / name).is_file():
            fail(f"baselines train wrote no {name}")
    config = (runs[0] / "config.yml").read_text()
    if "git_commit: null" not in config:
        fail("config.yml of an installed package names a git commit: it read a source tree")
    summary = json.loads((runs[0] / "summary.json").read_text())
    if summary["env_steps"] < 256:
        fail(f"baselines train stepped {summary['env_steps']} env steps, expected >= 256")
    say("python -m twolink_ve.baselines train --algo ppo (packaged hyperparameters)", t0)

    t0 = time.perf_counter()
    cmp = work / "compare"
    argv = ["-m", "twolink_ve.baselines", "compare", "--budget", "1024", "--seeds", "1"]
    # SB3 learners ran in train above; the native two keep compare quick and still give the
    # report its figure.
    argv += ["--learners", "qlearning", "passive", "--points", "4"]
    run(*argv, "--max-time", "0.2", "--out", str(cmp))
    report = (cmp / "report.md").read_text()
    if "learning_curves.png" not in report:
        fail(f"compare's report.md names no figure:\n{report}")
    figure(cmp / "learning_curves.png")
    run("-m", "twolink_ve.baselines", "report", str(cmp))
    say("python -m twolink_ve.baselines compare and report: report.md, learning_curves.png", t0)

    t0 = time.perf_counter()
    scale = work / "paper_scale.md"
    run("-m", "twolink_ve.baselines.paper_scale", "--out", str(scale), "--trials", "20")
    if "| bare |" not in scale.read_text():
        fail(f"paper_scale wrote no row of the bare arm:\n{scale.read_text()}")
    run("-m", "twolink_ve.baselines.bench", "--help")
    say("python -m twolink_ve.baselines.paper_scale (20 trials); bench --help", t0)


def main() -> None:
    stage = sys.argv[1] if len(sys.argv) > 1 else ""
    if stage not in ("core", "baselines"):
        raise SystemExit("usage: python -I wheel_smoke.py core|baselines")
    work = Path.cwd()
    installed_from_the_wheel(Path(sys.prefix).resolve())
    if stage == "core":
        single_env()
        vector_env()
        evolve(work)
    else:
        baselines(work)
    print(f"wheel smoke ({stage}): every check passed", flush=True)


if __name__ == "__main__":
    main()
