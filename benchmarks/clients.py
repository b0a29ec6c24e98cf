"""The RL libraries users already have, driven against the installed package.

    .venv/bin/python benchmarks/clients.py [--wheel FILE] [--venv DIR] [--out FILE] [--keep]

Builds the wheel (as ``pip install .`` does) unless ``--wheel`` gives one, installs it with
the ``[baselines]`` extra and rl-zoo3, TorchRL and moviepy from the package index into a fresh
venv outside the source tree (``--venv DIR``: into that one instead, e.g. the one
``scripts/wheel_check --keep`` left), and runs at tiny budgets, each in its own process from a
folder outside the tree: rl-zoo3's ``train``, ``enjoy`` and ``record_video`` on
``TwoLinkVE-v0``, TorchRL's ``GymEnv`` and ``GymWrapper`` (over the native vector env), and
Stable-Baselines3's PPO and ``VecVideoRecorder`` on the native VecEnv. The report
(``benchmarks/results/clients.md``, or ``--out``) gives what each did, with the versions and the
machine: a failing client is reported, never hidden, and the exit status is 0 when the report
was written. To spare a second download of PyTorch the fresh venv sees the third-party
packages of the interpreter running this script (a ``.pth`` line, after its own
site-packages); twolink_ve itself comes from the wheel, which is checked.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import textwrap
import time
from pathlib import Path

from machine import RESULTS, ROOT, commit, cores, cpu_model, table_head, utc_now

ENV_ID = "TwoLinkVE-v0"
EXTRA = ("rl_zoo3", "torchrl", "moviepy")
VERSIONS = (
    "twolink-ve",
    "gymnasium",
    "numpy",
    "stable-baselines3",
    "torch",
    "rl_zoo3",
    "torchrl",
    "tensordict",
    "moviepy",
    "imageio-ffmpeg",
)
#: Tiny PPO settings for rl-zoo3 (over its defaults for an env it has no file for).
ZOO_TINY = ["n_envs:2", "n_steps:256", "batch_size:64", "n_epochs:1"]
#: Every episode cut at 0.5 s (500 steps of 1 ms) so that videos and rollouts stay small.
ENV_KWARGS = {"max_time": 0.5}

# Each snippet, by its row's name, runs in the venv as `python -I -c`, from the work folder,
# and prints one line of JSON with what it measured.
SNIPPETS = {
    "TorchRL GymEnv (single env)": """
        import json
        import twolink_ve
        from torchrl.envs import GymEnv
        from torchrl.envs.utils import check_env_specs
        env = GymEnv("TwoLinkVE-v0", max_time=0.5)
        check_env_specs(env)
        td = env.rollout(100)
        steps = td.batch_size[0]
        print(json.dumps({"detail": f"check_env_specs passed; rollout of {steps} steps"}))
    """,
    "TorchRL GymWrapper over the native vector env": """
        import json
        import gymnasium as gym
        import twolink_ve
        from torchrl.envs import GymWrapper
        # TorchRL steps a vector env only with same-step or disabled autoreset.
        vec = gym.make_vec("TwoLinkVE-v0", num_envs=4, vectorization_mode="vector_entry_point",
                           max_time=0.05, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
        env = GymWrapper(vec)
        td = env.rollout(100, break_when_any_done=False)
        print(json.dumps({"detail": f"rollout batch size {list(td.batch_size)}"}))
    """,
    "SB3 PPO on NativeVecEnv": """
        import json
        from stable_baselines3 import PPO
        from twolink_ve.baselines.vec_env import NativeVecEnv
        venv = NativeVecEnv(4, {"obs_mode": "continuous", "max_time": 0.5})
        model = PPO("MlpPolicy", venv, n_steps=128, batch_size=64, n_epochs=1, seed=0)
        model.learn(1024)
        print(json.dumps({"detail": f"PPO learned {model.num_timesteps} env steps on 4 sub-envs"}))
    """,
    "SB3 VecVideoRecorder on NativeVecEnv": """
        import json, pathlib
        from stable_baselines3.common.vec_env import VecVideoRecorder
        from twolink_ve.baselines.vec_env import NativeVecEnv
        venv = NativeVecEnv(2, {"max_time": 0.5, "render_mode": "rgb_array"})
        rec = VecVideoRecorder(venv, "sb3_videos", record_video_trigger=lambda s: s == 0,
                               video_length=600)
        rec.reset()
        for _ in range(600):
            rec.step([rec.action_space.sample() for _ in range(2)])
        rec.close()
        (video,) = pathlib.Path("sb3_videos").glob("*.mp4")
        print(json.dumps({"video": str(video.resolve()), "steps": 600, "sim_seconds": 0.6}))
    """,
}


def log(message: str) -> None:
    print(f"clients: {message}", file=sys.stderr, flush=True)


def sh(argv: list, **kw) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(a) for a in argv], capture_output=True, text=True, **kw)


def must(argv: list, **kw) -> str:
    p = sh(argv, **kw)
    if p.returncode != 0:
        raise SystemExit(f"clients: `{' '.join(map(str, argv))}` failed:\n{p.stdout}{p.stderr}")
    return p.stdout


def clean_env(venv: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["VIRTUAL_ENV"] = str(venv)
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    env["SDL_AUDIODRIVER"] = "dummy"
    # Tiny networks: one torch thread, as the package's own baselines use.
    env["OMP_NUM_THREADS"] = "1"
    return env


def prepare_venv(root: Path, wheel: Path | None) -> Path:
    venv = root / "venv"
    python = venv / "bin" / "python"
    must([sys.executable, "-m", "venv", venv])
    if wheel is None:
        must([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", root / "dist", ROOT])
        (wheel,) = (root / "dist").glob("twolink_ve-*.whl")
    if sys.prefix != sys.base_prefix:
        here = sysconfig.get_paths()["purelib"]
        code = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
        there = must([python, "-c", code]).strip()
        Path(there, "_clients_reuse.pth").write_text(here + "\n")
        log(f"third-party packages also from {here}")
    log(f"installing {wheel.name}[baselines] and {', '.join(EXTRA)}")
    env = clean_env(venv)
    must([python, "-m", "pip", "install", "-q", f"{wheel}[baselines]", *EXTRA], env=env)
    return venv


def versions(python: Path, env: dict[str, str]) -> dict[str, str | None]:
    code = textwrap.dedent(
        f"""
        import json, platform, twolink_ve
        from importlib import metadata
        out = {{}}
        for name in {VERSIONS!r}:
            try:
                out[name] = metadata.version(name)
            except metadata.PackageNotFoundError:
                out[name] = None
        out["python"] = platform.python_version()
        out["twolink_ve.__file__"] = twolink_ve.__file__
        print(json.dumps(out))
        """
    )
    return json.loads(must([python, "-I", "-c", code], env=env))


def video_frames(python: Path, env: dict[str, str], video: str) -> tuple[int, float]:
    code = (
        "import sys, json, imageio_ffmpeg as f; "
        "print(json.dumps(f.count_frames_and_secs(sys.argv[1])))"
    )
    frames, secs = json.loads(must([python, "-I", "-c", code, video], env=env))
    return int(frames), float(secs)


def run_client(name: str, argv: list, work: Path, env: dict[str, str], timeout: float) -> dict:
    t0 = time.perf_counter()
    try:
        p = sh(argv, cwd=work, env=env, timeout=timeout)
        code, out, err = p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired as e:
        code, out, err = None, e.stdout or "", f"timed out after {timeout:.0f} s\n{e.stderr or ''}"
        out, err = (x.decode() if isinstance(x, bytes) else x for x in (out, err))
    seconds = time.perf_counter() - t0
    result = {"name": name, "ok": code == 0, "seconds": seconds, "exit": code, "stdout": out}
    if code != 0:
        result["error"] = "\n".join((err or out).strip().splitlines()[-12:])  # the last lines
    else:
        last = [line for line in out.strip().splitlines() if line.startswith("{")]
        if last:
            result.update(json.loads(last[-1]))
    log(f"{name}: {'pass' if result['ok'] else 'FAIL'} ({seconds:.1f} s)")
    return result


def clients(python: Path, work: Path, env: dict[str, str]) -> list[dict]:
    def run(name: str, argv: list, timeout: float = 900) -> dict:
        return run_client(name, argv, work, env, timeout)

    zoo = ["--algo", "ppo", "--env", ENV_ID, "--gym-packages", "twolink_ve", "-f", "zoo_logs"]
    env_kwargs = ["--env-kwargs", *(f"{k}:{v}" for k, v in ENV_KWARGS.items())]
    learn = [python, "-m", "rl_zoo3.train", *zoo, "-n", "1024", "--seed", "0", "--hyperparams"]
    learn += [*ZOO_TINY, *env_kwargs, "--eval-freq", "-1", "--log-interval", "-1"]
    train = run("rl-zoo3 train", learn, 600)
    play = [python, "-m", "rl_zoo3.enjoy", *zoo, "--exp-id", "1", "-n", "600", "--no-render"]
    enjoy = run("rl-zoo3 enjoy", [*play, *env_kwargs], 600)
    if train["ok"]:
        run_dir = work / "zoo_logs" / "ppo" / f"{ENV_ID}_1"
        model = run_dir / f"{ENV_ID}.zip"
        episodes = sum(len(p.read_text().splitlines()) - 2 for p in run_dir.glob("*.monitor.csv"))
        train["detail"] = (
            f"saved {model.name} ({model.stat().st_size / 1e3:.0f} kB); {episodes} training "
            "episodes in its monitor files"
            if model.is_file()
            else f"exited 0 but saved no {model}"
        )
        train["ok"] = model.is_file()
    if enjoy["ok"]:
        rewards = [x for x in enjoy["stdout"].splitlines() if x.startswith("Episode Reward")]
        enjoy["detail"] = f"episodes finished in 600 steps: {len(rewards)}; " + (
            rewards[-1] if rewards else "none finished"
        )
    # record_video has no --gym-packages: as given it cannot find the env. The same script
    # run after `import twolink_ve` (which registers it) is what a user can do instead.
    record = ["--algo", "ppo", "--env", ENV_ID, "-f", "zoo_logs", "--exp-id", "1", "-n", "600"]
    record += ["-o", "zoo_videos"]
    runpy = (
        "import runpy, sys, twolink_ve; sys.argv = ['record_video', *sys.argv[1:]]; "
        "runpy.run_module('rl_zoo3.record_video', run_name='__main__')"
    )
    direct = [python, "-m", "rl_zoo3.record_video", *zoo, *record[6:], *env_kwargs]
    after_import = [python, "-I", "-c", runpy, *record, *env_kwargs]
    results = [
        train,
        enjoy,
        run("rl-zoo3 record_video (with --gym-packages)", direct),
        run("rl-zoo3 record_video (run after `import twolink_ve`)", after_import),
    ]
    # That first form fails in rl-zoo3's own argument parser, before our code runs: the row
    # is shown as rl-zoo3's limitation, not as a failure of the env, and only for that error.
    if "unrecognized arguments: --gym-packages" in results[-2].get("error", ""):
        results[-2]["limitation"] = "rl-zoo3's record_video has no `--gym-packages` flag"
    for rec in results[-2:]:
        if rec["ok"]:
            videos = sorted((work / "zoo_videos").rglob("*.mp4"))
            if videos:
                rec.update(video=str(videos[-1]), steps=600, sim_seconds=0.6)
            else:
                rec.update(ok=False, error="record_video exited 0 but wrote no .mp4")
    results += [
        run(name, [python, "-I", "-c", textwrap.dedent(code)]) for name, code in SNIPPETS.items()
    ]
    for r in results:
        if r.get("video"):
            frames, secs = video_frames(python, env, r["video"])
            size = Path(r["video"]).stat().st_size
            slow = secs / r["sim_seconds"]
            pace = (
                "in real time"
                if abs(slow - 1) < 0.05
                else f"{slow:.1f}× {'slower' if slow > 1 else 'faster'} than the arm moves"
            )
            r["detail"] = (
                f"{r['steps']} env steps ({r['sim_seconds']} s of arm time) → {frames} frames, "
                f"a {secs:.1f} s video ({size / 1e3:.0f} kB): it plays {pace}"
            )
    return results


def write_report(out: Path, results: list[dict], vers: dict, argv: list[str], load: str) -> None:
    def cell(text: str) -> str:
        return text.replace("|", "\\|").replace("\n", " ")

    lines = [
        "# Outside clients against the installed wheel",
        "",
        f"Made by `{' '.join(argv)}` on {utc_now()}: "
        f"{cpu_model()}, {cores()} cores, load average {load} at the start (other jobs "
        "share the machine; the seconds are wall time of each client's process, imports "
        f"included). The script ran from the tree at commit {commit()}; twolink_ve was "
        f"imported from `{vers.pop('twolink_ve.__file__')}`.",
        "",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in vers.items()) + ".",
        "",
        f"Every episode is cut at {ENV_KWARGS['max_time']} s of arm time (`max_time`); rl-zoo3 "
        "trains PPO for 1 024 env steps with its default hyperparameters and "
        f"`--hyperparams {' '.join(ZOO_TINY)}`; the recorders record 600 env steps; torch "
        "runs on one thread (`OMP_NUM_THREADS=1`).",
        "",
        *table_head("client", "result", "seconds", "what it saw"),
    ]
    for r in results:
        if r.get("limitation"):
            status, what = "not offered", f"{r['limitation']}; the next row is the way round it"
        else:
            status = "pass" if r["ok"] else "**FAIL**"
            what = r.get("detail", "") if r["ok"] else f"exit {r['exit']}: see below"
        lines.append(f"| {r['name']} | {status} | {r['seconds']:.1f} | {cell(what)} |")
    failed = [r for r in results if not r["ok"] and not r.get("limitation")]
    if failed:
        lines += ["", "## What the failures said", ""]
        for r in failed:
            lines += [f"### {r['name']}", "", "```", r["error"], "```", ""]
    out.write_text("\n".join(lines).rstrip() + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--wheel", type=Path, help="install this wheel instead of building one")
    ap.add_argument("--venv", type=Path, help="use this venv (with the wheel in it)")
    ap.add_argument("--out", type=Path, default=RESULTS / "clients.md")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder")
    args = ap.parse_args()
    load = " ".join(Path("/proc/loadavg").read_text().split()[:3])
    root = Path(tempfile.mkdtemp(prefix="twolink_clients_")).resolve()
    try:
        if args.venv:
            venv = args.venv.resolve()
            must([venv / "bin" / "python", "-m", "pip", "install", "-q", *EXTRA])
        else:
            venv = prepare_venv(root, args.wheel.resolve() if args.wheel else None)
        env = clean_env(venv)
        python = venv / "bin" / "python"
        vers = versions(python, env)
        where = Path(vers["twolink_ve.__file__"]).resolve()
        if ROOT in where.parents:
            raise SystemExit(f"clients: twolink_ve is imported from the tree ({where})")
        work = root / "work"
        work.mkdir()
        results = clients(python, work, env)
        argv = [Path(sys.executable).name, "benchmarks/clients.py", *sys.argv[1:]]
        write_report(args.out, results, vers, argv, load)
        log(f"wrote {args.out}")
    finally:
        if args.keep:
            log(f"kept {root}")
        else:
            shutil.rmtree(root, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
