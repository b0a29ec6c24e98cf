"""``python -m twolink_ve.baselines train|compare`` at tiny budgets: the run folders, the
report, same seed → same result, a resumed compare equal to an uninterrupted one, and bad
arguments refused before any work starts."""

from __future__ import annotations

import contextlib
import io
import json
import os
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

from twolink_ve import ENV_ID
from twolink_ve._core import InvalidParameterError
from twolink_ve.baselines import compare, train
from twolink_ve.baselines import hyperparams as hp
from twolink_ve.baselines.__main__ import main

TINY = {
    "ppo": "n_envs: 2\n  n_steps: 64\n  batch_size: 64\n  n_epochs: 1\n  gamma: 0.999\n",
    "a2c": "n_envs: 2\n  n_steps: 8\n",
    "dqn": "n_envs: 2\n  learning_starts: 100\n  buffer_size: 2000\n  batch_size: 32\n",
    "sac": "n_envs: 2\n  learning_starts: 100\n  buffer_size: 2000\n  batch_size: 32\n"
    "  env_kwargs:\n    actions: continuous\n",
    "td3": "n_envs: 2\n  learning_starts: 100\n  buffer_size: 2000\n  batch_size: 32\n"
    "  noise_type: normal\n  noise_std: 0.1\n",
}


@pytest.fixture
def hyperparams(tmp_path: Path) -> str:
    """Small networks and rollouts: the code paths of the real files, in a fraction of the
    time."""
    d = tmp_path / "hyperparams"
    d.mkdir()
    for algo, body in TINY.items():
        (d / f"{algo}.yml").write_text(
            f"{ENV_ID}:\n  policy: MlpPolicy\n  policy_kwargs:\n    net_arch: [16]\n"
            f"  env_kwargs:\n    obs_mode: continuous\n  {body}"
        )
    return str(d)


def _train(hyperparams: str, out: Path, algo: str = "ppo", *extra: str) -> Path:
    argv = ["train", "--algo", algo, "--timesteps", "1000", "--seed", "3", "--out", str(out)]
    assert main([*argv, "--hyperparams", hyperparams, "--eval-freq", "500", *extra]) == 0
    (run,) = out.iterdir()
    return run


def test_train_writes_a_complete_run_folder(hyperparams: str, tmp_path: Path) -> None:
    run = _train(hyperparams, tmp_path / "runs", "ppo", "--env-kwargs", "max_time:0.2")
    assert run.name.startswith(f"{ENV_ID}__ppo__3__")
    for f in ("config.yml", "monitor.csv", "episodes.csv", "evaluations.csv", "model.zip"):
        assert (run / f).is_file(), f
    summary = json.loads((run / "summary.json").read_text())
    assert summary["env_steps"] >= 1000 and summary["episodes"] > 0
    import yaml

    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["env_kwargs"] == {"obs_mode": "continuous", "max_time": 0.2}
    assert config["hyperparams"]["n_steps"] == 64 and config["versions"]["stable-baselines3"]


@pytest.mark.parametrize("algo", ["a2c", "dqn", "sac", "td3"])
def test_train_every_algorithm(hyperparams: str, tmp_path: Path, algo: str) -> None:
    run = _train(hyperparams, tmp_path / "runs", algo, "--env-kwargs", "max_time:0.1")
    assert json.loads((run / "summary.json").read_text())["env_steps"] >= 1000


def test_a_run_leaves_no_log_folder_in_the_temp_directory(
    hyperparams: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SB3's default logger makes an empty folder in the temp directory per agent; a grid of
    runs would leave hundreds. (PyTorch's one compiler cache of the user is its own.)"""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))
    monkeypatch.delenv("SB3_LOGDIR", raising=False)
    monkeypatch.setattr("tempfile.tempdir", None)
    _train(hyperparams, tmp_path / "runs", "ppo", "--env-kwargs", "max_time:0.1")
    assert [p.name for p in tmp.iterdir() if p.name.startswith("SB3-")] == []


def test_same_seed_same_result(hyperparams: str, tmp_path: Path) -> None:
    a = _train(hyperparams, tmp_path / "a", "ppo", "--env-kwargs", "max_time:0.1")
    b = _train(hyperparams, tmp_path / "b", "ppo", "--env-kwargs", "max_time:0.1")
    assert (a / "episodes.csv").read_text() == (b / "episodes.csv").read_text()


def test_runs_named_alike_get_a_folder_each(
    hyperparams: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Two runs of one algorithm and seed started in the same second have the same name:
    each gets a folder of its own (`-2`), whether the first finished before the second was
    prepared or both were prepared before either wrote."""
    monkeypatch.setattr(train, "run_name", lambda algo, seed: f"{ENV_ID}__{algo}__{seed}__1")
    out = tmp_path / "runs"

    def config(body: str) -> train.TrainConfig:
        return train.TrainConfig(
            algo="ppo", timesteps=200, seed=3, out=str(out), body=body, hyperparams=hyperparams,
            eval_freq=0, env_kwargs={"max_time": 0.05},
        )  # fmt: skip

    train.run(train.prepare(config("first")), quiet=True)
    second, third = train.prepare(config("second")), train.prepare(config("third"))
    train.run(second, quiet=True)
    train.run(third, quiet=True)
    import yaml

    bodies = {
        d.name: yaml.safe_load((d / "config.yml").read_text())["body"] for d in out.iterdir()
    }
    stem = f"{ENV_ID}__ppo__3__1"
    assert bodies == {stem: "first", f"{stem}-2": "second", f"{stem}-3": "third"}
    assert all((out / d / "summary.json").is_file() for d in bodies)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["train", "--algo", "qlearning"], "invalid choice"),
        (
            ["train", "--algo", "ppo", "--timesteps", "-5"],
            "invalid value '-5': expected an integer >= 1",
        ),
        (
            ["compare", "--budget", "-1", "--out", "X"],
            "invalid value '-1': expected an integer >= 1",
        ),
        (["compare", "--budget", "100", "--out", "X", "--learners", "trpo"], "invalid choice"),
        (["train", "--algo", "ppo", "--env-kwargs", "genome"], "key:value"),
    ],
)
def test_bad_arguments_are_argparse_errors(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as e:
        main([a.replace("X", str(tmp_path / "c")) for a in argv])
    assert e.value.code == 2
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("algo", "kwargs", "message"),
    [
        ("dqn", ["actions:continuous"], "dqn needs a discrete action set"),
        ("sac", ["actions:table8"], "sac needs actions='continuous'"),
        ("td3", ["genome:0017845"], "genome '0017845' sets the actions"),
        ("ppo", ["obs_mode:pixels"], "obs_mode"),
        ("ppo", ["stiffness:(-1,0)"], "k1"),
        ("ppo", ["stifness:(1,1)"], "unknown env kwargs ['stifness']"),
        ("ppo", ["render_mode:rgb_array"], "unknown env kwargs ['render_mode']"),
    ],
)
def test_unusable_action_sets_and_bad_env_kwargs_fail_before_work(
    hyperparams: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    algo: str,
    kwargs: list[str],
    message: str,
) -> None:
    out = tmp_path / "runs"
    argv = ["train", "--algo", algo, "--out", str(out), "--hyperparams", hyperparams]
    assert main([*argv, "--env-kwargs", *kwargs]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("TwoLinkVE-v0: [\n", "cannot read the hyperparameter file"),
        ("TwoLinkVE-v0: 3\n", "expected a mapping of hyperparameters, not 3"),
        ("TwoLinkVE-v0:\n  n_envs: 1\nTwoLinkVE-v0:bare: [1]\n", "[TwoLinkVE-v0:bare]"),
        (
            "TwoLinkVE-v0:\n  policy_kwargs: {}\nTwoLinkVE-v0:bare:\n  policy_kwargs: 3\n",
            "`policy_kwargs` must be a mapping",
        ),
        ("\udcff", "cannot read the hyperparameter file"),
        (
            "TwoLinkVE-v0:\n  policy_kwargs: {activation_fn: [tanh]}\n",
            "activation_fn ['tanh']: expected one of tanh, relu, elu, leaky_relu",
        ),
    ],
)
@pytest.mark.parametrize("command", ["train", "compare"])
def test_damaged_hyperparameter_files_are_refused_before_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str, command: str
) -> None:
    hp_dir = tmp_path / "hp"
    hp_dir.mkdir()
    (hp_dir / "ppo.yml").write_bytes(text.encode(errors="surrogateescape"))
    out = tmp_path / "out"
    argv = {
        "train": ["train", "--algo", "ppo", "--body", "bare", "--timesteps", "10"],
        "compare": ["compare", "--budget", "100", "--learners", "ppo"],
    }[command]
    assert main([*argv, "--hyperparams", str(hp_dir), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(hp_dir / "ppo.yml") in err, err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize(
    ("algo", "line", "message"),
    [
        ("ppo", "batch_size: -3", "`batch_size` must be greater than 1"),
        ("ppo", "learning_rate: banana", "must be a float or a callable"),
        ("dqn", "train_freq: [4, banana]", "banana"),
    ],
)
@pytest.mark.parametrize("command", ["train", "compare"])
def test_hyperparameter_values_the_algorithm_refuses_are_refused_before_work(
    hyperparams: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    algo: str,
    line: str,
    message: str,
    command: str,
) -> None:
    path = Path(hyperparams) / f"{algo}.yml"
    path.write_text(path.read_text() + f"  {line}\n")
    out = tmp_path / "out"
    argv = {
        "train": ["train", "--algo", algo, "--timesteps", "10"],
        "compare": ["compare", "--budget", "100", "--learners", algo],
    }[command]
    assert main([*argv, "--hyperparams", hyperparams, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(path) in err, err
    assert "Traceback" not in err and "run folder" not in err and not out.exists(), err


def test_more_sub_envs_than_the_vector_env_takes_is_refused_before_work(
    hyperparams: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    argv = ["train", "--algo", "ppo", "--timesteps", "10", "--n-envs", "1000000000"]
    assert main([*argv, "--hyperparams", hyperparams, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "`num_envs` = 1000000000: expected an integer from 1 to 16777216" in err, err
    assert "run folder" not in err and not out.exists(), err


@pytest.mark.parametrize("command", ["train", "compare"])
def test_an_output_path_through_a_file_is_refused_before_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("kept")
    argv = {
        "train": ["train", "--algo", "ppo", "--timesteps", "10"],
        "compare": ["compare", "--budget", "100", "--learners", "ppo"],
    }[command]
    for out in (blocker, blocker / "below"):
        assert main([*argv, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"invalid --out {out}: {blocker} is not a folder" in err, err
    assert blocker.read_text() == "kept"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


def test_a_failure_to_write_during_the_run_is_an_error_line_and_exit_1(
    hyperparams: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    def full(*args: object, **kwargs: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(train, "run", full)
    argv = ["train", "--algo", "ppo", "--timesteps", "10", "--hyperparams", hyperparams]
    assert main([*argv, "--out", str(tmp_path / "runs")]) == 1
    err = capsys.readouterr().err
    assert "error: [Errno 28] No space left on device" in err and "Traceback" not in err


def test_python_api_errors_are_value_errors(hyperparams: str, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="algo 'trpo'"):
        train.prepare(train.TrainConfig(algo="trpo", out=str(tmp_path)))
    with pytest.raises(ValueError, match="timesteps"):
        train.prepare(train.TrainConfig(algo="ppo", timesteps=-3, hyperparams=hyperparams))
    with pytest.raises(ValueError, match="budget"):
        compare.prepare(compare.CompareConfig(budget=-10, out=str(tmp_path / "c")))
    with pytest.raises(ValueError, match="evolve-run"):
        compare.prepare(
            compare.CompareConfig(budget=10, out=str(tmp_path / "c"), evolve_run=str(tmp_path))
        )
    assert not (tmp_path / "c").exists()


def _compare(out: Path, hyperparams: str, **kw) -> compare.Plan:
    return compare.prepare(
        compare.CompareConfig(
            budget=2000,
            seeds=1,
            out=str(out),
            learners=kw.pop("learners", ("qlearning", "ppo", "passive")),
            hyperparams=hyperparams,
            points=10,
            eval_freq=0,
            max_time=0.3,
            **kw,
        )
    )


def _cells(out: Path) -> dict[str, dict]:
    cells = {}
    for p in sorted((out / "cells").glob("*.json")):
        c = json.loads(p.read_text())
        cells[p.name] = {k: v for k, v in c.items() if k not in compare.TIMING_KEYS}
    return cells


def test_compare_smoke_and_resume_equals_uninterrupted(
    hyperparams: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    whole = tmp_path / "whole"
    compare.run(_compare(whole, hyperparams))
    report = (whole / "report.md").read_text()
    assert "2,000 env steps" in report and "Q-learning (paper, native)" in report
    try:
        import matplotlib  # noqa: F401

        assert (whole / "learning_curves.png").stat().st_size > 0
    except ImportError:
        assert "No plot" in report
    # paper-evolved and the default evolve-best are one body: 2 bodies x 3 learners.
    assert len(_cells(whole)) == 6

    split = tmp_path / "split"
    compare.run(_compare(split, hyperparams), stop_after=2)
    assert len(_cells(split)) == 2
    # A run killed mid-way leaves a folder without summary.json: it is removed and rerun.
    assert not compare.cell_path(split, "bare", "passive", 0).exists()
    stale = split / "runs" / "paper-evolved" / f"{ENV_ID}__ppo__0__123"
    stale.mkdir(parents=True)
    (stale / "config.yml").write_text("partial")
    compare.run(_compare(split, hyperparams))
    assert "resuming: 2 of 6 cells already done" in capsys.readouterr().err
    assert not stale.exists()
    assert _cells(split) == _cells(whole)

    with pytest.raises(ValueError, match="other settings"):
        compare.prepare(compare.CompareConfig(budget=4000, out=str(split)))


def test_native_learner_spends_its_budget_to_the_step(tmp_path: Path) -> None:
    plan = compare.prepare(
        compare.CompareConfig(
            budget=20_000, points=4, learners=("passive",), out=str(tmp_path / "c")
        )
    )
    cell = compare._native_cell(plan, plan.bodies[1], "passive", 0)
    # The evolved body alone succeeds at step 2 800 of every trial (docs/MODEL.md): seven
    # trials finish, and the eighth is cut at the budget, as SB3 cuts its last episode.
    assert cell["trials"] == 7 and cell["env_steps"] == 20_000
    assert cell["steps_to_first_success"] == 2_800
    assert cell["eval_success_rate"] == 1.0
    assert [e["env_steps"] for e in cell["evaluations"]] == [4_000, 8_000, 12_000, 16_000, 20_000]
    assert cell["success_rate"] == 1.0 and cell["curve"][0] == 1.0
    assert np.isclose(cell["curve_steps"][-1], 20_000)


def test_budgets_in_arm_time_give_each_control_step_its_own_row(
    hyperparams: str, tmp_path: Path
) -> None:
    plan = compare.prepare(
        compare.CompareConfig(
            budget=None,
            arm_time=2.0,
            arm_time_for={"dqn": 0.5},
            evolved_arm_time=0.4,
            frame_skips=(10, 1),
            seeds=2,
            out=str(tmp_path / "arm"),
            learners=("qlearning", "ppo", "dqn", "passive"),
            hyperparams=hyperparams,
            points=4,
            max_time=0.3,
        )
    )
    rows = plan.settings["rows"]
    assert rows == ["qlearning", "ppo", "dqn", "passive", "ppo-fs10", "dqn-fs10"]
    # Arm time / (frame skip x 1 ms) env steps: the same arm time at either control step.
    assert plan.budget("bare", "ppo") == 2000 and plan.budget("bare", "ppo-fs10") == 200
    assert plan.budget("bare", "dqn") == 500 and plan.budget("bare", "dqn-fs10") == 50
    assert plan.budget("paper-evolved", "ppo-fs10") == 40
    assert plan.budget("paper-evolved", "qlearning") == 400
    # Two bodies; five learning rows x two seeds, and the passive body once.
    assert len(plan.cells) == 2 * (5 * 2 + 1)
    assert ("bare", "ppo-fs10", 1) in plan.cells


def test_a_row_at_ten_milliseconds_runs_and_resumes_apart(
    hyperparams: str, tmp_path: Path
) -> None:
    def config() -> compare.CompareConfig:
        return compare.CompareConfig(
            budget=None,
            arm_time=1.0,
            frame_skips=(1, 10),
            seeds=1,
            out=str(tmp_path / "fs"),
            learners=("ppo",),
            hyperparams=hyperparams,
            points=4,
            eval_freq=0,
            max_time=0.3,
        )

    out = tmp_path / "fs"
    compare.run(compare.prepare(config()), stop_after=3)
    fast = json.loads(compare.cell_path(out, "bare", "ppo-fs10", 0).read_text())
    slow = json.loads(compare.cell_path(out, "bare", "ppo", 0).read_text())
    assert fast["frame_skip"] == 10 and fast["control_dt"] == pytest.approx(0.01)
    assert fast["budget"] == 100 and slow["budget"] == 1000
    assert "__ppo-fs10__0__" in fast["run_dir"]
    assert (out / fast["run_dir"] / "summary.json").exists()
    # A resume cleans up unfinished runs of its own row only: the 1 ms and 10 ms rows of
    # one learner and seed keep apart.
    compare.run(compare.prepare(config()))
    assert (out / slow["run_dir"] / "summary.json").exists()
    assert (out / fast["run_dir"] / "summary.json").exists()
    report = (out / "report.md").read_text()
    assert "PPO, 10 ms control step" in report and "bare arm 1 s of arm time" in report


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"budget": 100, "arm_time": 1.0}, "not both"),
        ({"budget": None, "arm_time": -1.0}, "positive number of seconds"),
        ({"budget": None, "arm_time": float("nan")}, "positive number of seconds"),
        ({"budget": None, "arm_time": 1.0, "arm_time_for": {"trpo": 1.0}}, "unknown learners"),
        ({"budget": 100, "evolved_arm_time": 1.0}, "go with arm_time"),
        ({"budget": 100, "frame_skips": (0,)}, "frame skip"),
        ({"budget": 100, "frame_skips": ()}, "frame_skips is empty"),
        (
            {"budget": 100, "learners": ("qlearning", "passive"), "frame_skips": (10,)},
            r"nothing to run: qlearning and passive run at frame skip 1 only, "
            r"frame_skips = \(10,\)",
        ),
        ({"budget": 2**64}, "budget"),
        ({"budget": 100, "max_time": 1e300}, "max_time"),
        ({"budget": 100, "learners": ("qlearning",), "max_time": -1.0}, "max_time"),
    ],
)
def test_bad_budgets_are_refused_before_any_work(
    kwargs: dict, message: str, tmp_path: Path
) -> None:
    out = tmp_path / "bad"
    with pytest.raises(InvalidParameterError, match=message):
        compare.prepare(
            compare.CompareConfig(out=str(out), **{"learners": ("passive",), **kwargs})
        )
    assert not out.exists()


def test_cells_run_in_parallel_equal_cells_run_one_by_one(
    hyperparams: str, tmp_path: Path
) -> None:
    one, two = tmp_path / "one", tmp_path / "two"
    compare.run(_compare(one, hyperparams), jobs=1)
    compare.run(_compare(two, hyperparams), jobs=2)
    assert _cells(two) == _cells(one)
    with pytest.raises(ValueError, match="jobs"):
        compare.run(_compare(tmp_path / "three", hyperparams), jobs=0)


def test_a_second_compare_into_a_busy_folder_is_refused(hyperparams: str, tmp_path: Path) -> None:
    out = tmp_path / "busy"
    plan = _compare(out, hyperparams)
    with compare._lock(out):
        with pytest.raises(ValueError, match="in use by another compare"):
            compare.run(plan)
        assert not (out / "cells").exists()
    compare.run(plan)  # free again once the first has ended
    assert len(_cells(out)) == 6


@pytest.mark.parametrize("algo", hp.ALGOS)
def test_hyperparameter_files_are_package_data(algo: str) -> None:
    # Read through importlib.resources, as from an installed wheel: nothing beside the tree.
    packaged = resources.files("twolink_ve.baselines").joinpath("hyperparameters", f"{algo}.yml")
    assert packaged.is_file()
    params = hp.load(algo, ENV_ID)
    assert params == hp.load(algo, ENV_ID, directory=Path(str(hp.default_dir())))
    assert params["n_envs"] >= 1 and params["policy"] == "MlpPolicy"


def test_hyperparams_folder_overrides_the_packaged_files(hyperparams: str, tmp_path: Path) -> None:
    assert hp.load("ppo", ENV_ID, directory=Path(hyperparams))["n_steps"] == 64
    assert hp.load("ppo", ENV_ID)["n_steps"] != 64
    with pytest.raises(ValueError, match=r"must hold ppo\.yml"):
        hp.load("ppo", ENV_ID, directory=tmp_path)


def test_a_finished_compare_takes_more_seeds_and_runs_only_the_new_cells(
    hyperparams: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grown = tmp_path / "grown"
    compare.run(_compare(grown, hyperparams, seeds_for={}))
    assert len(_cells(grown)) == 6
    more = {"bare:ppo": 3, "qlearning": 2}
    compare.run(_compare(grown, hyperparams, seeds_for=more))
    # Two more seeds of bare × PPO, one more of Q-learning on each of the two bodies.
    assert "resuming: 6 of 10 cells already done" in capsys.readouterr().err
    meta = json.loads((grown / "compare.json").read_text())
    saved = meta["settings"]
    assert saved["seeds_for"] == {"bare:ppo": 3, "qlearning": 2}
    # The sitting that added them is on record with its versions.
    (added,) = meta["added"]
    assert added["seeds_for"] == saved["seeds_for"] and added["versions"] == meta["versions"]
    assert compare.seeds_of(saved, "bare", "ppo") == 3
    assert compare.seeds_of(saved, "paper-evolved", "ppo") == 1
    assert compare.seeds_of(saved, "paper-evolved", "passive") == 1

    fresh = tmp_path / "fresh"
    compare.run(_compare(fresh, hyperparams, seeds_for=more))
    assert _cells(grown) == _cells(fresh)
    report = (grown / "report.md").read_text()
    assert "Cells finished: 10 of 10" in report
    assert "3 for `bare` × PPO" in report
    assert "- Seeds added later (bare:ppo 3, qlearning 2; 1 per other cell): twolink-ve" in report
    assert "2 for Q-learning (paper, native) on every body" in report
    # No cell may lose a seed it has; other settings stay fixed.
    with pytest.raises(ValueError, match=r"fewer seeds \(bare × ppo: 3 → 2\)"):
        _compare(grown, hyperparams, seeds_for={"bare:ppo": 2, "qlearning": 2})
    with pytest.raises(ValueError, match="fewer seeds"):
        _compare(grown, hyperparams, seeds_for={})
    with pytest.raises(ValueError, match="seeds_for key 'bare:trpo'"):
        _compare(tmp_path / "new", hyperparams, seeds_for={"bare:trpo": 2})
    with pytest.raises(ValueError, match="seeds_for key 'arm:ppo'"):
        _compare(tmp_path / "new", hyperparams, seeds_for={"arm:ppo": 2})
    with pytest.raises(ValueError, match=r"seeds_for\[ppo\] 0"):
        _compare(tmp_path / "new", hyperparams, seeds_for={"ppo": 0})
    assert not (tmp_path / "new").exists()
    # The CLI takes them as ROW=N and BODY:ROW=N, and refuses anything else with exit 2.
    with pytest.raises(SystemExit) as e:
        main(["compare", "--budget", "10", "--out", str(tmp_path / "cli"), "--seeds-for", "ppo"])
    assert e.value.code == 2 and not (tmp_path / "cli").exists()


def test_report_of_a_folder_that_holds_no_compare_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``report`` on a folder with no compare.json, or with one that is not a compare's: exit
    2 with the folder or file named, nothing written."""
    empty = tmp_path / "empty"
    empty.mkdir()
    cases = {tmp_path / "none": "holds no compare.json", empty: "holds no compare.json"}
    for name, text in {"bad": "{bad", "list": "[1, 2]", "other": '{"settings": 3}'}.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "compare.json").write_text(text)
        cases[tmp_path / name] = "compare.json"
    for folder, needle in cases.items():
        assert main(["report", str(folder)]) == 2
        err = capsys.readouterr().err
        assert str(folder) in err and needle in err, err
        assert "Traceback" not in err, err
    assert not (tmp_path / "none").exists() and not any(empty.iterdir())
    for name in ("bad", "list", "other"):
        assert [p.name for p in (tmp_path / name).iterdir()] == ["compare.json"]


def test_a_damaged_or_foreign_cell_is_refused_with_its_file_named(
    hyperparams: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A cell file that is not whole JSON, not a cell, another cell's, or not one of the
    compare's cells: `report` and a resumed `compare` exit 2 naming the file and leave the
    report as it was; they never fold it into the report."""
    import shutil

    done = tmp_path / "done"
    compare.run(_compare(done, hyperparams, learners=("qlearning", "passive")), log=io.StringIO())
    good = json.loads((done / "cells" / "bare__qlearning__0.json").read_text())
    damage = {
        "bare__qlearning__0.json": [
            '{"body": "ba',
            "",
            "[1, 2]",
            "{}",
            json.dumps({k: good[k] for k in ("body", "learner", "seed")}),  # no figures
            json.dumps({**good, "successes": "lots"}),
            json.dumps({**good, "success_rate": float("nan")}),
            json.dumps({**good, "curve": [0.5, 2.0]}),
        ],
        "bare__passive__0.json": [json.dumps(good)],  # another cell's contents
        "zzz__qlearning__9.json": [json.dumps({**good, "body": "zzz", "seed": 9})],
    }
    for name, texts in damage.items():
        for text in texts:
            out = tmp_path / "copy"
            shutil.rmtree(out, ignore_errors=True)
            shutil.copytree(done, out)
            (out / "cells" / name).write_text(text)
            before = (out / "report.md").read_bytes()
            for argv in (["report", str(out)], None):
                if argv is None:
                    plan = _compare(out, hyperparams, learners=("qlearning", "passive"))
                    with pytest.raises(InvalidParameterError) as e:
                        compare.run(plan, log=io.StringIO())
                    err = str(e.value)
                else:
                    assert main(argv) == 2, text
                    err = capsys.readouterr().err
                assert str(out / "cells" / name) in err and "Traceback" not in err, err
            assert (out / "report.md").read_bytes() == before


def test_the_report_of_a_compare_with_no_cell_done_says_so(
    hyperparams: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "started"
    plan = _compare(out, hyperparams, learners=("qlearning", "passive"))
    compare.run(plan, stop_after=1, log=io.StringIO())
    for p in (out / "cells").iterdir():
        p.unlink()
    assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no cell of the compare" in err and "0 of 4" in err, err
    assert not (out / "report.md").exists()


def test_a_report_killed_at_any_write_leaves_each_file_whole(
    hyperparams: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The report's files (cells.csv, the figures where matplotlib is installed, report.md)
    are each the old one or the new one after a kill at any of their writes, never a part."""
    import os
    import shutil

    from twolink_ve.baselines import report

    real = os.replace
    writes: list[object] = []

    def counted(src: object, dst: object) -> None:
        writes.append(dst)
        real(src, dst)

    old = tmp_path / "old"
    compare.run(_compare(old, hyperparams))
    new = tmp_path / "new"
    shutil.copytree(old, new)
    (new / "cells" / "bare__passive__0.json").unlink()
    monkeypatch.setattr(os, "replace", counted)
    report.write(new)
    monkeypatch.undo()
    files = sorted(p.name for p in new.iterdir() if p.is_file())
    assert {"cells.csv", "report.md"} <= set(files)
    # Every write of the report goes through one rename, and each renamed file changes.
    assert len(writes) >= 2
    for name in {Path(str(w)).name for w in writes}:
        assert (new / name).read_bytes() != (old / name).read_bytes(), name

    for kill_at in range(len(writes)):
        killed = tmp_path / f"killed{kill_at}"
        shutil.copytree(old, killed)
        (killed / "cells" / "bare__passive__0.json").unlink()
        calls: list[object] = []

        def replace(
            src: object, dst: object, calls: list[object] = calls, at: int = kill_at
        ) -> None:
            calls.append(dst)
            if len(calls) > at:
                raise KeyboardInterrupt
            real(src, dst)

        monkeypatch.setattr(os, "replace", replace)
        with pytest.raises(KeyboardInterrupt):
            report.write(killed)
        monkeypatch.undo()
        assert sorted(p.name for p in killed.iterdir() if p.is_file()) == files, kill_at
        changed = 0
        for name in files:
            got = (killed / name).read_bytes()
            assert got in ((old / name).read_bytes(), (new / name).read_bytes()), (kill_at, name)
            changed += got != (old / name).read_bytes()
        assert changed == kill_at


def test_paper_scale_writes_its_table_and_refuses_a_bad_out(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from twolink_ve.baselines import paper_scale

    out = tmp_path / "new" / "scale.md"
    assert paper_scale.main(["--out", str(out), "--trials", "30", "--seeds", "2"]) == 0
    table = out.read_text()
    assert "| bare |" in table and "| paper-evolved |" in table and " ± " in table
    runs = json.loads(out.with_suffix(".json").read_text())
    assert [len(v) for v in runs.values()] == [2, 2]
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert paper_scale.main(["--out", str(blocker / "x.md"), "--trials", "30"]) == 2
    assert "is not a folder" in capsys.readouterr().err


@pytest.mark.parametrize("missing", ["stable_baselines3", "torch", "yaml"])
def test_without_the_baselines_extra_the_commands_say_how_to_install_it(
    hyperparams: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    missing: str,
) -> None:
    # A core install (`pip install twolink-ve`) has none of these: each command that needs
    # one is refused with the extra to install, not a ModuleNotFoundError traceback.
    import sys

    for name in [m for m in sys.modules if m == missing or m.startswith(missing + ".")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, missing, None)
    out = tmp_path / "out"
    for argv in (
        ["train", "--algo", "ppo", "--timesteps", "10"],
        ["compare", "--budget", "100", "--learners", "ppo"],
    ):
        assert main([*argv, "--hyperparams", hyperparams, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"needs the `{missing}` module" in err, err
        assert 'pip install "twolink-ve[baselines]"' in err and "Traceback" not in err, err
        assert not out.exists()


def test_a_compare_that_fails_at_any_write_is_run_again_to_the_same_cells(
    hyperparams: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A full disk at each write of a compare in turn (compare.json first, then the cells,
    then the report): the same command run again finishes it, with the cells of a run that
    never failed. A failure before compare.json was in place left a folder (its lock and an
    empty cells/) that the command then refused as someone else's."""
    import errno
    import os

    whole = tmp_path / "whole"
    compare.run(_compare(whole, hyperparams, learners=("qlearning", "passive")))
    real = os.replace
    for at in range(1, 100):
        out = tmp_path / f"full{at}"
        calls = []

        def replace(src: object, dst: object, calls: list = calls, at: int = at) -> None:
            calls.append(dst)
            if len(calls) == at:
                raise OSError(errno.ENOSPC, "No space left on device")
            real(src, dst)

        monkeypatch.setattr(os, "replace", replace)
        try:
            compare.run(_compare(out, hyperparams, learners=("qlearning", "passive")))
            failed = False
        except OSError:
            failed = True
        monkeypatch.undo()
        assert not [p for p in out.rglob("*.tmp")], at
        if not failed:
            assert len(calls) < at
            break
        compare.run(_compare(out, hyperparams, learners=("qlearning", "passive")))
        assert _cells(out) == _cells(whole), at
    assert at > 3


def _children(pid: int) -> set[int]:
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(OSError):
            found |= {int(c) for c in (task / "children").read_text().split()}
    return found


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] not in "ZX"
    except (OSError, IndexError):
        return False


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads /proc")
def test_the_workers_of_a_killed_compare_end_with_it(hyperparams: str, tmp_path: Path) -> None:
    """A compare killed with SIGKILL cannot stop its workers; they must not go on training
    and writing into the folder with no lock held."""
    import subprocess
    import sys
    import time

    code = (
        "from twolink_ve.baselines import compare\n"
        "plan = compare.prepare(compare.CompareConfig(budget=10**6, seeds=1, "
        f"out={str(tmp_path / 'c')!r}, learners=('ppo',), hyperparams={hyperparams!r}, "
        "points=10, eval_freq=0, max_time=0.3))\n"
        "compare.run(plan, jobs=2)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    workers: set[int] = set()
    while time.monotonic() < deadline and len(workers) < 2:
        workers = {
            c
            for c in _children(p.pid)
            if b"resource_tracker" not in Path(f"/proc/{c}/cmdline").read_bytes()
        }
        time.sleep(0.2)
    assert len(workers) == 2, "the workers never started"
    time.sleep(3)  # into their cells
    p.kill()
    p.wait()
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.2)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, 9)
    assert not left, "workers outlived the compare"


def test_a_compare_whose_trials_never_end_still_reports(tmp_path: Path) -> None:
    """The passive bodies end no trial within 1 000 steps: the report says so, it does not
    fail on a figure with no curve."""
    out = tmp_path / "p"
    compare.run(
        compare.prepare(
            compare.CompareConfig(budget=1000, seeds=1, out=str(out), learners=("passive",))
        )
    )
    assert (out / "report.md").is_file() and (out / "learning_curves.png").is_file()


def test_a_seed_sb3_cannot_take_is_refused_before_the_folder(
    hyperparams: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "runs"
    argv = ["train", "--algo", "ppo", "--out", str(out), "--hyperparams", hyperparams]
    assert main([*argv, "--seed", str(2**32)]) == 2
    assert "invalid seed 4294967296: expected an integer from 0 to 4294967295" in (
        capsys.readouterr().err
    )
    assert not out.exists()


def test_a_compare_json_without_its_settings_is_refused_by_name(
    hyperparams: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "d"
    compare.run(_compare(out, hyperparams, learners=("passive",)), log=io.StringIO())
    for settings in (
        {},
        {"budget": 2000, "seeds": 1, "learners": [], "points": 10, "max_time": 0.3, "bodies": [3]},
    ):
        (out / "compare.json").write_text(json.dumps({"settings": settings}))
        assert main(["report", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"invalid {out / 'compare.json'}: its settings" in err, err
        with pytest.raises(InvalidParameterError, match="its settings"):
            compare.run(_compare(out, hyperparams, learners=("passive",)), log=io.StringIO())


def test_a_resumed_compare_removes_what_killed_writers_left(
    hyperparams: str, tmp_path: Path
) -> None:
    out = tmp_path / "c"
    plan = _compare(out, hyperparams, learners=("passive",))
    compare.run(plan, log=io.StringIO())
    dead = 2**22 + 12345  # above Linux's largest process number: no process has it
    left = [out / f".report.md.{dead}.tmp", out / "cells" / f".bare__passive__0.json.{dead}.tmp"]
    live = out / f".notes.{os.getpid()}.tmp"
    for p in [*left, live]:
        p.write_text("partial")
    compare.run(plan, log=io.StringIO())
    assert not any(p.exists() for p in left) and live.exists()
