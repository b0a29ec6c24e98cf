"""``python -m twolink_ve.evolve`` with the local executor: the native binary's run folder
byte for byte (but for the wall time), resume, bad input refused with exit code 2 before
anything is written, and a clear word when Ray is asked for but not installed."""

from __future__ import annotations

import os
import subprocess
import sys
import types
from pathlib import Path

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
    for flag in ("--config", "--resume", "--executor {local,ray}", "--address", "--max-retries"):
        assert flag in h.stdout, flag


def test_resume_continues_an_interrupted_run(tmp_path: Path) -> None:
    whole = tmp_path / "whole"
    assert main([*SMALL, "-q", "--out", str(whole)]) == 0
    # A run stopped after its first generation: the folder as the driver leaves it.
    part = tmp_path / "part"
    evo = Evolution(seed=3, population=12, generations=3, trials=30)
    run = RunDir.create(part, evo)
    evo.step()
    run.save_generation(evo)
    assert main(["--resume", str(part), "-q"]) == 0
    assert_same_run(whole, part)
    # Resuming a finished run writes the same files again.
    assert main(["--resume", str(part), "-q"]) == 0
    assert_same_run(whole, part)


@pytest.mark.parametrize(
    ("args", "code", "message"),
    [
        (["--population", "0"], 2, "`population` = 0: expected an integer >= 1"),
        (["--population", "-3"], 2, "invalid value '-3'"),
        (["--crossover", "1.5"], 2, "`crossover` = 1.5"),
        (["--trials", "many"], 2, "invalid value 'many'"),
        (["--integrator", "leapfrog"], 2, "integrator 'leapfrog'"),
        (["--seed", str(2**64)], 2, "`seed`"),
        (["--config", "/nonexistent.toml"], 2, "/nonexistent.toml"),
        (["--executor", "slurm"], 2, "invalid choice: 'slurm'"),
        (["--address", "auto"], 2, "--address only apply to --executor ray"),
        (["--executor", "ray", "--threads", "2"], 2, "--threads is for --executor local"),
        (["--resume", "/nonexistent-run"], 2, "checkpoint.json"),
        (["--resume", "x", "--seed", "1"], 2, "drop --trials, --seed and --integrator"),
        (["--resume", "x", "--population", "4"], 2, "drop --population"),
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


def test_an_existing_run_folder_is_not_overwritten(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "keep.txt").write_text("mine")
    assert main([*SMALL, "--out", str(tmp_path)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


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


def test_the_evolve_function_survives_the_module_import() -> None:
    # Importing the CLI module rebinds the package's attribute `evolve` to the module.
    import twolink_ve.evolve

    assert isinstance(twolink_ve.evolve, types.ModuleType)
    r = twolink_ve.evolve(population=2, generations=1, trials=2)
    assert len(r["history"]) == 1
