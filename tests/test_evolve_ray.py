"""``python -m twolink_ve.evolve --executor ray`` on a local Ray instance (2 CPUs, no
dashboard, loopback only): the same run as ``--executor local`` on any number of tasks, and a
worker killed mid-generation costs its batch a retry, not the run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# Ray reads these once, at its first import: keep the instance on the loopback address and
# send no usage statistics.
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

ray = pytest.importorskip(
    "ray", reason="Ray is not installed (it comes with the [test] and [ray] extras)"
)

from _evolve_runs import SMALL, assert_same_run  # noqa: E402

from twolink_ve.evolve import main  # noqa: E402
from twolink_ve.evolve._executors import KILL_HOOK  # noqa: E402


@pytest.fixture(scope="module")
def cluster():
    assert not ray.is_initialized()
    ray.init(num_cpus=2, include_dashboard=False, logging_level="warning")
    node = ray.nodes()[0]
    assert node["NodeManagerAddress"] == "127.0.0.1", "the test instance stays on loopback"
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def local_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("local") / "run"
    assert main([*SMALL, "-q", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize(
    ("batches", "task_cpus"),
    [(None, None), ("5", "1")],
    ids=["one task of 2 CPUs", "five tasks of 1 CPU"],
)
def test_ray_gives_the_local_run(
    cluster: None, local_run: Path, tmp_path: Path, batches: str | None, task_cpus: str | None
) -> None:
    extra = []
    if batches:
        extra = ["--batches", batches, "--task-cpus", task_cpus]
    out = tmp_path / "ray"
    assert main([*SMALL, "-q", "--executor", "ray", *extra, "--out", str(out)]) == 0
    assert_same_run(local_run, out)
    assert ray.is_initialized(), "a Ray session the driver did not start is left running"


def test_a_killed_worker_costs_a_retry_not_the_run(
    cluster: None,
    local_run: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    # The first attempt of batch 2 of generation 2 kills its own worker process while it
    # learns its genomes.
    monkeypatch.setenv(KILL_HOOK, "2:2")
    out = tmp_path / "ray"
    args = [*SMALL, "--executor", "ray", "--batches", "3", "--task-cpus", "1", "--out", str(out)]
    assert main(args) == 0
    err = capsys.readouterr().err
    retry = "generation 2: batch 2 of 3 (3 genomes) lost its worker (WorkerCrashedError)"
    assert retry in err
    assert "retried tasks (1):" in err
    assert_same_run(local_run, out)


def test_a_batch_that_keeps_dying_stops_the_run_and_resume_finishes_it(
    cluster: None,
    local_run: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setenv(KILL_HOOK, "3:1:9")
    out = tmp_path / "ray"
    args = [*SMALL, "--executor", "ray", "--batches", "2", "--task-cpus", "1"]
    assert main([*args, "--max-retries", "1", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "generation 3: batch 1 of 2" in err and "more than --max-retries 1" in err
    assert f"--resume {out}" in err
    # The checkpoint still holds the two generations done, and nothing else was written.
    assert json.loads((out / "checkpoint.json").read_text())["generation"] == 3
    assert len((out / "generations.csv").read_text().splitlines()) == 3
    assert not (out / "best.json").exists()
    monkeypatch.delenv(KILL_HOOK)
    assert main(["--resume", str(out), "-q", "--executor", "ray"]) == 0
    assert_same_run(local_run, out)


def test_ray_flags_are_checked(cluster: None, tmp_path: Path, capsys) -> None:
    out = tmp_path / "ray"
    assert main([*SMALL, "--executor", "ray", "--task-cpus", "64", "--out", str(out)]) == 2
    assert "invalid --task-cpus 64: the largest node of the Ray cluster has 2 CPUs" in (
        capsys.readouterr().err
    )
    assert not out.exists()
    assert main([*SMALL, "--executor", "ray", "--batches", "0", "--out", str(out)]) == 2
    assert "invalid value '0'" in capsys.readouterr().err


@pytest.mark.parametrize("address", ["127.0.0.1:1", "no-such-host.invalid:6379"])
def test_an_unreachable_cluster_is_named_quickly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], address: str
) -> None:
    out = tmp_path / "ray"
    start = time.monotonic()
    assert main([*SMALL, "--executor", "ray", "--address", address, "--out", str(out)]) == 2
    assert time.monotonic() - start < 30
    err = capsys.readouterr().err
    assert f"cannot reach the Ray cluster at --address {address}" in err
    assert not out.exists()


def _processes_marked(mark: str) -> list[int]:
    """Processes whose environment holds ``TWOLINK_TEST_MARK=mark``: the driver's and every
    process it started, Ray's workers included (they inherit the environment)."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            env = (proc / "environ").read_bytes()
        except OSError:
            continue
        if f"TWOLINK_TEST_MARK={mark}".encode() in env.split(b"\0"):
            found.append(int(proc.name))
    return found


def test_ctrl_c_during_a_task_stops_cleanly(tmp_path: Path) -> None:
    mark = f"{os.getpid()}-{time.monotonic_ns()}"
    env = dict(os.environ, TWOLINK_TEST_MARK=mark)
    env.pop("RAY_ADDRESS", None)
    out = tmp_path / "ray"
    args = ["--seed", "2", "--population", "24", "--generations", "3", "--trials", "3000"]
    # The driver with ``ray.cancel`` spied on: a task of the run's own Ray instance is never
    # cancelled (a cancel that meets the task's reply aborts Ray 2.61's core); shutting the
    # instance down stops it.
    driver = (
        "import sys, ray\n"
        "def spy(*a, **k): print('ray.cancel called', file=sys.stderr, flush=True)\n"
        "ray.cancel = spy\n"
        "from twolink_ve.evolve import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    p = subprocess.Popen(
        [sys.executable, "-c", driver, *args, "--executor", "ray", "--out", str(out)],
        env=env,
        stdin=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stderr is not None
    line = p.stderr.readline()  # printed once the tasks can be sent
    assert line.startswith("evolve:"), line
    time.sleep(1.5)
    assert p.poll() is None, "the run ended before it was interrupted"
    p.send_signal(signal.SIGINT)
    code = p.wait(timeout=120)
    err = line + p.stderr.read()
    assert code == 130, err
    assert "interrupted after generation" in err and f"--resume {out}" in err
    assert "Tried to complete task" not in err
    assert "ray.cancel called" not in err
    deadline = time.monotonic() + 30
    while _processes_marked(mark) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert _processes_marked(mark) == [], "Ray processes left behind"


def test_a_generation_given_up_on_a_joined_cluster_cancels_its_tasks(
    cluster: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A Ray session this run did not start outlives it: the tasks of the generation given up
    # are cancelled, so that they free its CPUs.
    from twolink_ve.evolve._executors import RayExecutor
    from twolink_ve.trainers import Evolution

    evolution = Evolution(seed=3, population=12, generations=2, trials=3000)
    executor = RayExecutor(batches=2, task_cpus=1)
    cancelled = []
    monkeypatch.setattr(ray, "cancel", lambda ref, **kw: cancelled.append((ref, kw)))

    def interrupt(*_args) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(executor, "_collect", interrupt)
    with pytest.raises(KeyboardInterrupt):
        executor.evaluate(evolution.ask(), evolution.settings_toml, evolution.generation)
    # Both tasks: the one that finished was never collected.
    assert [kw for _ref, kw in cancelled] == [{"force": True}] * 2
    executor.close()
    assert ray.is_initialized(), "a Ray session the driver did not start is left running"


def test_ctrl_c_as_the_last_task_comes_back_is_not_lost(cluster: None) -> None:
    # Ctrl-C that lands while the generation's last answer is read (after the loop's last
    # check) still stops the run: the generation is given up, not finished as if no key
    # was pressed.
    from twolink_ve.evolve._executors import RayExecutor
    from twolink_ve.trainers import Evolution

    evolution = Evolution(seed=3, population=12, generations=2, trials=3000)
    executor = RayExecutor(batches=1, task_cpus=1)
    collect = executor._collect

    def collect_then_ctrl_c(*args) -> None:
        collect(*args)
        os.kill(os.getpid(), signal.SIGINT)

    executor._collect = collect_then_ctrl_c  # type: ignore[method-assign]
    before = signal.getsignal(signal.SIGINT)  # SIG_IGN where the suite runs in the background
    with pytest.raises(KeyboardInterrupt):
        executor.evaluate(evolution.ask(), evolution.settings_toml, evolution.generation)
    assert signal.getsignal(signal.SIGINT) == before, "the caller's handler is back"
    executor.close()


def test_an_unreachable_cluster_in_ray_address_is_named_quickly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ray reads ``RAY_ADDRESS`` when no ``--address`` is given, and retried it for minutes."""
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:1")
    out = tmp_path / "ray"
    start = time.monotonic()
    assert main([*SMALL, "--executor", "ray", "--out", str(out)]) == 2
    assert time.monotonic() - start < 30
    assert "cannot reach the Ray cluster at RAY_ADDRESS=127.0.0.1:1" in capsys.readouterr().err
    assert not out.exists()


def test_an_empty_address_is_refused_in_words(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "ray"
    assert main([*SMALL, "--executor", "ray", "--address", "", "--out", str(out)]) == 2
    assert "invalid --address '': expected auto, HOST:PORT" in capsys.readouterr().err
    assert not out.exists()
