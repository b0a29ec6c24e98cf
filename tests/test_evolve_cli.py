"""``python -m twolink_ve.evolve`` with the local executor: the native binary's run folder
byte for byte (but for the wall time), resume, bad input refused with exit code 2 before
anything is written, and a clear word when Ray is asked for but not installed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from _evolve_runs import ROOT, SMALL, assert_same_run, generations_without_time

from twolink_ve.evolve import main
from twolink_ve.trainers import Evolution, RunDir


def native_binary() -> Path | None:
    """The `evolve` binary `cargo test` or `cargo build` left, the newest if both."""
    given = os.environ.get("TWOLINK_EVOLVE_BIN")
    if given:
        return Path(given)
    found = [ROOT / "target" / p / "evolve" for p in ("debug", "release")]
    found = [p for p in found if p.exists()]
    return max(found, key=lambda p: p.stat().st_mtime) if found else None


def test_local_run_is_the_native_binarys_run(tmp_path: Path) -> None:
    binary = native_binary()
    if binary is None:
        pytest.skip("no evolve binary: run `cargo test` or `cargo build --bin evolve` first")
    native = tmp_path / "native"
    subprocess.run([binary, *SMALL, "--quiet", "--out", native], check=True)
    assert main([*SMALL, "--quiet", "--out", str(tmp_path / "py")]) == 0
    assert_same_run(native, tmp_path / "py")
    rows = generations_without_time(tmp_path / "py")
    assert len(rows) == 4 and rows[0].startswith("generation,mean_fitness")


def test_module_runs_and_reports(tmp_path: Path) -> None:
    out = tmp_path / "run"
    p = subprocess.run(
        [sys.executable, "-m", "twolink_ve.evolve", *SMALL, "--threads", "1", "--out", out],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "evolve: 3 generations × 12 individuals × 30 trials, seed 3, 1 threads" in p.stderr
    assert "generation 3/3: mean" in p.stderr and "done in" in p.stderr
    assert (out / "best.json").exists()
    h = subprocess.run(
        [sys.executable, "-m", "twolink_ve.evolve", "--help"], capture_output=True, text=True
    )
    assert h.returncode == 0
    for flag in ("--config", "--resume", "--learning", "--executor <NAME>", "--max-retries"):
        assert flag in h.stdout, flag


def test_the_flags_are_the_binarys(capsys: pytest.CaptureFixture[str]) -> None:
    """Every flag of the native run is in --help, as the binary lists it (the flags are
    declared once, in the binary's parser), and a bad one gets the binary's own message and
    exit code."""
    binary = native_binary()
    if binary is None:
        pytest.skip("no evolve binary: run `cargo test` or `cargo build --bin evolve` first")
    native = subprocess.run([binary, "--help"], capture_output=True, text=True, check=True)
    assert main(["--help"]) == 0
    ours = capsys.readouterr().out
    assert ours.startswith("Evolve the springs") and "Where the fitness is computed:" in ours
    listed = [
        line
        for line in native.stdout.split("Options:")[1].splitlines()
        if line.strip().startswith("-") and "--help" not in line and "--version" not in line
    ]
    assert len(listed) == 14
    for line in listed:
        assert line in ours, line
    bad = ["--population", "many"]
    theirs = subprocess.run([binary, *bad], capture_output=True, text=True)
    assert main(bad) == theirs.returncode == 2
    first = capsys.readouterr().err.splitlines()[0]
    assert first == theirs.stderr.splitlines()[0]
    assert first.startswith("error: invalid value 'many' for '--population <N>'")


def _module(*args: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "twolink_ve.evolve", *map(str, args)],
        capture_output=True,
        text=True,
    )


def test_the_binarys_other_commands_run_from_the_module(tmp_path: Path) -> None:
    """`eval`, `compare` and `landscape` from an installed package, with the binary's output,
    files and exit codes (its own code, run in the Python process)."""
    p = _module("eval", "--genome", "0007845", "--trials", "40", "--json", "--out", tmp_path / "e")
    assert p.returncode == 0, p.stderr
    report = json.loads(p.stdout)
    assert report["genome"] == [0, 0, 0, 7, 8, 4, 5] and report["trials"] == 40
    assert {"summary.json", "response.csv", "response.png"} <= _names(tmp_path / "e")
    p = _module("compare", "--trials", "40", "--window", "10", "--out", tmp_path / "c")
    assert p.returncode == 0, p.stderr
    assert {"success_rate.csv", "success_rate.png"} <= _names(tmp_path / "c")
    p = _module("landscape", "--help")
    assert p.returncode == 0 and "Usage: python -m twolink_ve.evolve landscape" in p.stdout
    p = _module("eval", "--genome", "0007x45")
    assert p.returncode == 2 and "gene 5 = `x` is not an integer" in p.stderr
    p = _module("-q", "eval", "--genome", "0007845")
    assert p.returncode == 2 and "`eval` is a command: it comes first" in p.stderr
    assert _module("help", "compare").returncode == 0
    assert "commands" in _module("--help").stdout.lower()
    binary = native_binary()
    if binary is not None:  # the same report as the binary's, all but the time it took
        theirs = subprocess.run(
            [binary, "eval", "--genome", "0007845", "--trials", "40", "--json"],
            capture_output=True,
            text=True,
            check=True,
        )
        mine = {k: v for k, v in report.items() if k != "seconds"}
        assert mine == {k: v for k, v in json.loads(theirs.stdout).items() if k != "seconds"}


def test_ctrl_c_stops_the_binarys_commands_at_once(tmp_path: Path) -> None:
    """As it stops the binary: the process ends by the signal, with no report of success."""
    import signal

    argv = [sys.executable, "-m", "twolink_ve.evolve", "compare", "--trials", "2000000"]
    p = subprocess.Popen([*argv, "--out", str(tmp_path / "c")], stdout=subprocess.PIPE, text=True)
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    try:
        out, _ = p.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        raise AssertionError("Ctrl-C did not stop the command") from None
    assert p.returncode == -signal.SIGINT and "compare:" not in out


def _names(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


def test_resume_continues_an_interrupted_run(tmp_path: Path) -> None:
    whole = tmp_path / "whole"
    assert main([*SMALL, "-q", "--out", str(whole)]) == 0
    # A run stopped after its first generation: the folder as the driver leaves it.
    part = tmp_path / "part"
    evo = Evolution(seed=3, population=12, generations=3, trials=30)
    run = RunDir.create(part, evo)
    evo.step()
    run.save_generation(evo)
    run.close()
    assert main(["--resume", str(part), "-q"]) == 0
    assert_same_run(whole, part)
    # Resuming a finished run writes the same files again.
    assert main(["--resume", str(part), "-q"]) == 0
    assert_same_run(whole, part)


@pytest.mark.parametrize(
    ("args", "code", "message"),
    [
        (
            ["--population", "0"],
            2,
            "'0' for '--population <N>': expected a whole number from 1 to 1048576",
        ),
        (["--population", "-3"], 2, "invalid value '-3'"),
        (["--crossover", "1.5"], 2, "`crossover` = 1.5"),
        (["--trials", "many"], 2, "invalid value 'many'"),
        (["--integrator", "leapfrog"], 2, "unknown integrator `leapfrog`"),
        (["--seed", str(2**64)], 2, "for '--seed <S>'"),
        (["--config", "/nonexistent.toml"], 2, "/nonexistent.toml"),
        (["--executor", "slurm"], 2, "invalid choice: 'slurm'"),
        (["--address", "auto"], 2, "--address applies only to --executor ray"),
        (["--executor", "ray", "--threads", "2"], 2, "--threads is for --executor local"),
        (["--resume", "/nonexistent-run"], 2, "checkpoint.json"),
        (["--resume", "x", "--seed", "1"], 2, "drop --trials, --seed and --integrator"),
        (["--resume", "x", "--population", "4"], 2, "cannot be used with '--population <N>'"),
    ],
)
def test_bad_input_is_refused_before_anything_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], code: int, message: str
) -> None:
    out = tmp_path / "out"
    extra = [] if "--resume" in args else ["--out", str(out)]
    assert main([*args, *extra]) == code
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_without_out_both_take_the_same_default_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No --out: runs/evolve__seed<S>__<unix time> in the working folder, the same rule in the
    binary and the module, and a name another run took gets -2 appended."""
    binary = native_binary()
    if binary is None:
        pytest.skip("no evolve binary: run `cargo test` or `cargo build --bin evolve` first")
    monkeypatch.chdir(tmp_path)
    now = int(time.time())
    taken = {f"evolve__seed3__{t}" for t in range(now - 1, now + 60)}
    for name in taken:  # every second the runs below can start in is taken already
        (tmp_path / "runs" / name).mkdir(parents=True)
        (tmp_path / "runs" / name / "keep.txt").write_text("mine")
    assert main([*SMALL, "--quiet"]) == 0
    subprocess.run([binary, *SMALL, "--quiet"], check=True)
    made = sorted({p.name for p in (tmp_path / "runs").iterdir()} - taken)
    assert len(made) == 2, made
    for name in made:
        base, _, n = name.rpartition("-")
        assert base in taken and n in ("2", "3"), name
        assert (tmp_path / "runs" / name / "generations.csv").exists()
    for name in taken:
        assert [p.name for p in (tmp_path / "runs" / name).iterdir()] == ["keep.txt"]


def test_an_existing_run_folder_is_not_overwritten(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "keep.txt").write_text("mine")
    assert main([*SMALL, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "not empty" in err and "--resume" not in err
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]
    # A folder that holds a run: the message says how to continue it.
    run = tmp_path / "run"
    assert main([*SMALL, "--out", str(run), "--quiet"]) == 0
    assert main([*SMALL, "--out", str(run)]) == 2
    assert f"--resume {run}" in capsys.readouterr().err


def test_a_taken_folder_is_refused_before_ray_starts(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    started = []

    class Ray:  # stands in for the cluster, which takes seconds to start
        def __init__(self, **_kw: Any) -> None:
            started.append(True)

        def close(self) -> None:
            pass

    monkeypatch.setattr("twolink_ve.evolve._cli.RayExecutor", Ray)
    (tmp_path / "keep.txt").write_text("mine")
    (tmp_path / "file").write_text("")
    for out, why in ((tmp_path, "not empty"), (tmp_path / "file" / "run", "is a file")):
        assert main([*SMALL, "--executor", "ray", "--out", str(out)]) == 2
        assert why in capsys.readouterr().err
    assert not started
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "keep.txt"]


def test_without_ray_local_works_and_ray_says_how_to_install_it(tmp_path: Path) -> None:
    def run(*args: str) -> subprocess.CompletedProcess[str]:
        code = (
            "import sys; sys.modules['ray'] = None\n"  # as if Ray were not installed
            "from twolink_ve.evolve import main\n"
            f"sys.exit(main({list(args)!r}))\n"
        )
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)

    p = run("--executor", "ray", "--out", str(tmp_path / "ray"))
    assert p.returncode == 2, p.stderr
    assert "pip install 'twolink-ve[ray]'" in p.stderr
    assert not (tmp_path / "ray").exists()
    p = run(*SMALL, "--executor", "local", "--out", str(tmp_path / "local"))
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "local" / "best.json").exists()


def _finished_run_killed_before_its_last_row(run: Path) -> None:
    """The folder as a kill right after the last checkpoint's rename leaves it."""
    rows = (run / "generations.csv").read_text().splitlines(keepends=True)
    (run / "generations.csv").write_text("".join(rows[:-1]))
    for name in ("best.json", "response.csv", "response.png", "fitness.png"):
        (run / name).unlink()


def test_resume_repairs_a_run_killed_after_its_last_checkpoint(tmp_path: Path) -> None:
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    assert main([*SMALL, "-q", "--out", str(whole)]) == 0
    assert main([*SMALL, "-q", "--out", str(killed)]) == 0
    _finished_run_killed_before_its_last_row(killed)
    assert main(["--resume", str(killed), "-q"]) == 0
    assert_same_run(whole, killed)


def _driver(*args: str, **kw: Any) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "twolink_ve.evolve", *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def _wait_for(path: Path, seconds: float = 60.0) -> None:
    deadline = time.monotonic() + seconds
    while not path.exists():
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.005)


LONGER = ["--seed", "2", "--population", "16", "--generations", "2", "--trials", "1500"]


def test_a_run_killed_in_its_first_generation_resumes(tmp_path: Path) -> None:
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    assert main([*LONGER, "-q", "--threads", "1", "--out", str(whole)]) == 0
    p = _driver(*LONGER, "-q", "--threads", "1", "--out", str(killed))
    _wait_for(killed / "config.toml")
    time.sleep(0.05)
    p.kill()
    p.wait()
    assert not (killed / "generations.csv").exists(), "the run was not killed in generation 1"
    assert main(["--resume", str(killed), "-q"]) == 0
    assert_same_run(whole, killed)


def test_a_folder_has_one_writer(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    p = _driver(*LONGER, "-q", "--threads", "1", "--out", str(run))
    _wait_for(run / "config.toml")
    # A second writer while the first is at work, from another process: refused.
    assert main(["--resume", str(run), "-q"]) == 2
    assert "in use by another evolve run" in capsys.readouterr().err
    running = p.poll() is None
    assert p.wait() == 0, p.stderr.read() if p.stderr else ""
    assert running, "the first run ended before the second started"
    # In one process too: a folder held open is not opened again.
    evo = Evolution(seed=3, population=12, generations=3, trials=30)
    with RunDir.create(tmp_path / "held", evo) as held:
        assert main(["--resume", str(tmp_path / "held"), "-q"]) == 2
        assert "in use by another evolve run" in capsys.readouterr().err
        assert not held.closed
    assert held.closed
    assert main(["--resume", str(tmp_path / "held"), "-q"]) == 0


def test_default_folders_started_together_are_one_each(tmp_path: Path) -> None:
    procs = [
        _driver(
            "--seed",
            "1",
            "--population",
            "4",
            "--generations",
            "1",
            "--trials",
            str(t),
            "-q",
            cwd=tmp_path,
        )
        for t in (20, 21, 22)
    ]
    assert [p.wait() for p in procs] == [0, 0, 0]
    folders = sorted((tmp_path / "runs").iterdir())
    trials = sorted(
        int(f.joinpath("config.toml").read_text().split("trials = ")[1].split()[0])
        for f in folders
    )
    assert trials == [20, 21, 22]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--threads", "5000"], "from 0 to 1024"),
        (["--population", "4294967296"], "from 1 to 1048576"),
        (["--trials", "4294967295"], "from 1 to 10000000"),
    ],
)
def test_a_bad_count_is_refused_before_the_folder_exists(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    out = tmp_path / "out"
    # Each flag once: a flag given twice is refused as such, as by the binary.
    assert main(["--seed", "3", "--generations", "1", *args, "--out", str(out)]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


def test_a_closed_stderr_loses_the_progress_not_the_run(tmp_path: Path) -> None:
    """``... 2>&1 | head -1``: the progress has nowhere to go, and the run goes on."""
    out = tmp_path / "run"
    p = _driver(*SMALL, "--threads", "1", "--out", str(out))
    assert p.stderr is not None
    p.stderr.close()
    assert p.wait(timeout=120) == 0
    assert (out / "best.json").is_file()


@pytest.mark.skipif(not Path("/usr/bin/strace").exists(), reason="needs strace")
def test_an_io_error_while_the_folder_is_made_is_the_machines_not_bad_input(
    tmp_path: Path,
) -> None:
    """The first fsync is of the new folder's config.toml: an I/O error there is exit code 1
    (the machine failed), as it is later in the run; 2 says the input was bad."""
    out = tmp_path / "run"
    strace = ["/usr/bin/strace", "-f", "-o", os.devnull, "-e", "inject=fsync:error=EIO:when=1"]
    run = [sys.executable, "-m", "twolink_ve.evolve", *SMALL, "--threads", "1", "--out", out]
    p = subprocess.run([*strace, *run], capture_output=True, text=True)
    assert p.returncode == 1, p.stderr
    assert "Input/output error" in p.stderr
