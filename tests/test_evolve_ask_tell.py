"""A GA run from Python, by its loop (``Evolution.run``) or ask/tell: the same run as the
native ``evolve``, whoever computes the fitness, in whatever order the answers come; bad
input is refused by name."""

from __future__ import annotations

import copy
import json
import pickle
import random
import re
import threading

import numpy as np
import pytest

import twolink_ve
from twolink_ve import InvalidGenomeError, InvalidParameterError, TwoLinkError
from twolink_ve.trainers import (
    EVALUATION_KEYS,
    Evolution,
    RunDir,
    evaluate_genomes,
    merge_evaluations,
)

SMALL = {"seed": 5, "population": 10, "generations": 3}
TRIALS = 20


def without_seconds(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


def as_text(genomes: np.ndarray) -> list[str]:
    return ["".join(str(g) for g in row) for row in genomes]


def test_run_is_the_loop_of_step_wherever_the_fitness_is_learned() -> None:
    stepped = Evolution(**SMALL, trials=TRIALS, threads=1)
    while not stepped.finished:
        stepped.step()
    here = Evolution(**SMALL, trials=TRIALS, threads=2)
    rows: list[dict] = []
    assert here.run(on_generation=rows.append) is None
    assert here.finished and rows == here.history()
    assert without_seconds(rows) == without_seconds(stepped.history())
    asked: list[tuple[int, int]] = []

    elsewhere = Evolution(**SMALL, trials=TRIALS, threads=1)
    settings = elsewhere.settings_toml

    def shuffled(genomes: np.ndarray, generation: int) -> dict:
        # Three batches, answered in a shuffled order, as from a cluster.
        asked.append((generation, len(genomes)))
        parts = [evaluate_genomes(genomes[i::3], settings) for i in range(3)]
        random.Random(generation).shuffle(parts)
        return merge_evaluations(parts)

    elsewhere.run(shuffled)
    assert without_seconds(elsewhere.history()) == without_seconds(stepped.history())
    assert elsewhere.best() == stepped.best()
    # Called once per generation with genomes to learn, with the generation's number.
    assert [g for g, _ in asked] == sorted({g for g, _ in asked})
    assert sum(n for _, n in asked) == elsewhere.known


def test_run_stops_on_false_and_keeps_a_callbacks_exception() -> None:
    evo = Evolution(**SMALL, trials=TRIALS, threads=1)
    evo.run(on_generation=lambda row: row["generation"] < 2)
    assert len(evo.history()) == 2 and evo.generation == 3

    class Stop(Exception):
        pass

    def fail_in_generation_3(genomes: np.ndarray, generation: int) -> dict:
        if generation == 3:
            raise Stop("from the callable")
        return evaluate_genomes(genomes, settings)

    evo = Evolution(**SMALL, trials=TRIALS, threads=1)
    settings = evo.settings_toml
    with pytest.raises(Stop, match="from the callable"):
        evo.run(fail_in_generation_3)
    assert len(evo.history()) == 2 and evo.generation == 3
    for interrupt in (
        lambda g, n: (_ for _ in ()).throw(KeyboardInterrupt),
        lambda g, n: {"genomes": g},
    ):
        before = evo.checkpoint()
        with pytest.raises((KeyboardInterrupt, InvalidParameterError)):
            evo.run(interrupt)
        assert evo.checkpoint() == before, "a failed generation changes nothing"
    with pytest.raises(KeyError):
        evo.run(on_generation=lambda row: {}["x"])
    assert len(evo.history()) == 3 and evo.finished
    with pytest.raises(InvalidParameterError, match="callable"):
        Evolution(**SMALL).run(3)  # type: ignore[arg-type]


def test_tell_in_any_order_gives_the_run_of_step() -> None:
    stepped = Evolution(**SMALL, trials=TRIALS, threads=2)
    while not stepped.finished:
        stepped.step()
    driven = Evolution(**SMALL, trials=TRIALS, threads=1)
    rng = random.Random(0)
    while not driven.finished:
        asked = driven.ask()
        assert len(set(as_text(asked))) == len(asked), "each genome asked once"
        # Three batches, answered in a shuffled order, as from a cluster.
        parts = [driven.evaluate(asked[i::3], threads=1) for i in range(3)]
        rng.shuffle(parts)
        row = driven.tell(merge_evaluations(parts), seconds=0.25)
        assert row["seconds"] == 0.25
    assert without_seconds(driven.history()) == without_seconds(stepped.history())
    assert driven.best() == stepped.best()
    native = Evolution(**SMALL, trials=TRIALS)
    native.run()
    assert without_seconds(driven.history()) == without_seconds(native.history())
    assert driven.best() == native.best()
    assert driven.known == sum(r["evaluations"] for r in driven.history())


def test_a_known_genome_is_not_asked_again() -> None:
    evo = Evolution(seed=1, population=30, generations=4, trials=5, threads=1)
    seen: set[str] = set()
    while not evo.finished:
        asked = set(as_text(evo.ask()))
        assert not asked & seen
        seen |= asked
        evo.tell(evo.evaluate(evo.ask()))
    assert evo.known == len(seen)


def test_checkpoint_round_trip_continues_the_run() -> None:
    whole = Evolution(**SMALL, trials=TRIALS, threads=1)
    while not whole.finished:
        whole.step()
    first = Evolution(**SMALL, trials=TRIALS, threads=1)
    first.step()
    text = first.checkpoint()
    assert json.loads(text)["generation"] == 2
    resumed = Evolution.from_checkpoint(text.encode(), threads=1)
    assert resumed.generation == 2 and len(resumed.history()) == 1
    while not resumed.finished:
        resumed.tell(resumed.evaluate(resumed.ask()))
    assert without_seconds(resumed.history()) == without_seconds(whole.history())
    with pytest.raises(InvalidParameterError, match="checkpoint"):
        Evolution.from_checkpoint("{not json")


def test_a_pickled_or_copied_run_goes_on_as_the_original() -> None:
    # As the checkpoint: a copy (pickle, deepcopy, a process pool's transfer) continues the
    # run exactly, and the original is left as it was.
    import copy
    import pickle

    first = Evolution(**SMALL, trials=TRIALS, threads=1)
    first.step()
    copies = [pickle.loads(pickle.dumps(first)), copy.deepcopy(first), copy.copy(first)]
    for run in [first, *copies]:
        assert run.generation == 2
        while not run.finished:
            run.step()
    rows = without_seconds(first.history())
    for c in copies:
        assert without_seconds(c.history()) == rows and c.best() == first.best()


def test_evaluate_genomes_is_evaluate_genome() -> None:
    evo = Evolution(seed=2, trials=TRIALS)
    out = evaluate_genomes(["0007845", [1, 1, 1, 7, 8, 4, 5]], evo.settings_toml, threads=2)
    assert set(out) == set(EVALUATION_KEYS)
    assert out["genomes"].tolist() == [[0, 0, 0, 7, 8, 4, 5], [1, 1, 1, 7, 8, 4, 5]]
    for i, g in enumerate(["0007845", "1117845"]):
        one = twolink_ve.evaluate_genome(g, run_seed=2, trials=TRIALS)
        for k in EVALUATION_KEYS[1:]:
            assert out[k][i] == one[k], k
    # Reference numbers (docs/MODEL.md): the evolved body of Fig. 5 succeeds in every trial,
    # at step 2 800.
    assert out["fitness"][0] == 100 * TRIALS and out["steps"][0] == 2800
    empty = evaluate_genomes(np.empty((0, 7), dtype=np.int64), evo.settings_toml)
    assert empty["fitness"].shape == (0,)


def test_run_dir_writes_the_folder_of_the_binary(tmp_path) -> None:
    evo = Evolution(**SMALL, trials=TRIALS, threads=1)
    run = RunDir.create(tmp_path / "run", evo)
    assert run.path == tmp_path / "run"
    assert (tmp_path / "run" / "config.toml").read_text() == evo.settings_toml
    evo.step()
    run.save_generation(evo)
    # The folder is locked while a RunDir holds it.
    with pytest.raises(InvalidParameterError, match="in use by another evolve run") as e:
        RunDir.open(tmp_path / "run", threads=1)
    assert "--out" not in str(e.value)  # words for the API as much as for the binary
    run.close()
    reopened, again = RunDir.open(tmp_path / "run", threads=1)
    assert again.generation == 2
    while not again.finished:
        again.step()
        reopened.save_generation(again)
    best = reopened.finish(again)
    on_disk = json.loads((tmp_path / "run" / "best.json").read_text())
    assert "".join(map(str, on_disk.pop("genome"))) == best.pop("genome")
    assert {k: on_disk[k] for k in best} == best
    for name in ("generations.csv", "response.csv", "response.png", "fitness.png"):
        assert (tmp_path / "run" / name).stat().st_size > 0
    # A row's keys are the columns of generations.csv, in order; its genome their digits.
    header, *lines = (tmp_path / "run" / "generations.csv").read_text().splitlines()
    assert all(list(r) == header.split(",") for r in again.history())
    assert [r["best_genome"] for r in again.history()] == [x.split(",")[4] for x in lines]
    with pytest.raises(InvalidParameterError, match="not empty"):
        RunDir.create(tmp_path / "run", evo)
    with pytest.raises(InvalidParameterError, match="checkpoint"):
        RunDir.open(tmp_path / "nothing")


def test_an_evolution_running_in_another_thread_is_busy_not_broken(tmp_path) -> None:
    evo = Evolution(seed=0, population=16, generations=4, trials=1000, threads=1)
    run_dir = RunDir.create(tmp_path / "run", evo)
    first = threading.Event()
    worker = threading.Thread(
        target=evo.run, kwargs={"run_dir": run_dir, "on_generation": lambda _row: first.set()}
    )
    worker.start()
    assert first.wait(60)
    calls = {
        "step": evo.step,
        "ask": evo.ask,
        "history": evo.history,
        "checkpoint": evo.checkpoint,
        "generation": lambda: evo.generation,
        "pickle": lambda: pickle.dumps(evo),
        "copy": lambda: copy.copy(evo),
        "run": evo.run,
        "save": lambda: run_dir.save_generation(evo),
    }
    tried = busy = 0
    while worker.is_alive() and tried < 200:
        for name, call in calls.items():
            try:
                call()
            except TwoLinkError as e:
                # Busy while the run goes on; a step after its end is refused as ever.
                assert "busy" in str(e) or "finished" in str(e), (name, e)
                busy += "busy" in str(e)
            tried += 1
    run_dir.close()  # while the run may still write: its own handle keeps the folder
    worker.join()
    assert busy > 0 and evo.finished
    assert pickle.loads(pickle.dumps(evo)).history() == evo.history()
    assert len((tmp_path / "run" / "generations.csv").read_text().splitlines()) == 5


def test_a_run_folder_refuses_another_runs_state(tmp_path) -> None:
    mine = Evolution(**SMALL, trials=TRIALS, threads=1)
    run = RunDir.create(tmp_path / "run", mine)
    for _ in range(2):
        mine.step()
        run.save_generation(mine)
    before = {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()}
    other = Evolution(**{**SMALL, "seed": 6}, trials=TRIALS, threads=1)
    other.step()
    behind = Evolution(**SMALL, trials=TRIALS, threads=1)
    behind.step()
    for write in (
        lambda: run.save_generation(other),
        lambda: run.finish(other),
        lambda: other.run(run_dir=run),
    ):
        with pytest.raises(InvalidParameterError, match=r"holds another run: .*`seed`"):
            write()
    with pytest.raises(InvalidParameterError, match=r"2 generations done .* lose"):
        run.save_generation(behind)
    assert {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()} == before
    run.close()
    _, again = RunDir.open(tmp_path / "run", threads=1)
    assert again.generation == 3


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"population": 0}, r"`population` = 0.*from 1 to 1048576"),
        ({"population": -1}, r"`population` = -1"),
        ({"crossover": 1.5}, r"`crossover` = 1.5"),
        ({"mutation": "often"}, r"`mutation` = 'often'.*number"),
        ({"elitism": 11, "population": 10}, r"`elitism` = 11"),
        ({"trials": 0}, r"`trials` = 0"),
        ({"seed": 2**64}, r"`seed`"),
        ({"seed": 2**63}, r"`seed` = 9223372036854775808.*0 to 9223372036854775807"),
        ({"generations": 2**63}, r"`generations` = 9223372036854775808.*9223372036854775807"),
        ({"integrator": "leapfrog"}, r"`integrator` = 'leapfrog'"),
        ({"config": "/nonexistent/paper.toml"}, r"/nonexistent/paper.toml"),
        ({"config": 3}, r"config 3"),
    ],
)
def test_bad_settings_are_named(kwargs: dict, match: str) -> None:
    with pytest.raises(InvalidParameterError, match=match):
        Evolution(**kwargs)


def test_the_largest_seed_and_generations_round_trip_through_a_run_folder(tmp_path) -> None:
    """config.toml holds integers up to 2⁶³ − 1: a run with more could never be reopened."""
    big = 2**63 - 1
    evo = Evolution(seed=big, generations=big, population=4, trials=2, threads=1)
    RunDir.create(tmp_path / "run", evo).close()
    run, again = RunDir.open(tmp_path / "run")
    run.close()
    assert (again.seed, again.generations) == (big, big)
    assert Evolution.from_settings(evo.settings_toml).seed == big


def test_a_bad_config_file_is_named(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[ga]\npopulaton = 3\n")
    with pytest.raises(InvalidParameterError, match=r"(?s)bad.toml.*populaton"):
        Evolution(bad)
    good = tmp_path / "good.toml"
    good.write_text("seed = 9\n[ga]\npopulation = 4\n")
    evo = Evolution(good, population=6)
    assert (evo.seed, evo.population_size) == (9, 6)


def test_tell_refuses_evaluations_that_do_not_answer_ask() -> None:
    evo = Evolution(**SMALL, trials=TRIALS, threads=1)
    answer = evo.evaluate(evo.ask())
    first = as_text(answer["genomes"])[0]
    short = {k: v[1:] for k, v in answer.items()}
    with pytest.raises(InvalidParameterError, match=f"without genome {first}"):
        evo.tell(short)
    twice = merge_evaluations([answer, {k: v[:1] for k, v in answer.items()}])
    with pytest.raises(InvalidParameterError, match="each asked genome once"):
        evo.tell(twice)
    wrong = dict(answer, timeouts=answer["timeouts"] + 1)
    with pytest.raises(InvalidParameterError, match="trials"):
        evo.tell(wrong)
    with pytest.raises(InvalidParameterError, match="missing keys"):
        evo.tell({"genomes": answer["genomes"]})
    with pytest.raises(InvalidParameterError, match="`fitness` of shape"):
        evo.tell(dict(answer, fitness=answer["fitness"][:2]))
    with pytest.raises(InvalidParameterError, match="`successes`"):
        evo.tell(dict(answer, successes=answer["successes"] * 0.5))
    with pytest.raises(InvalidParameterError, match=r"`fitness` 'abc'"):
        evo.tell(dict(answer, fitness="abc"))  # not read letter by letter
    with pytest.raises(InvalidParameterError, match=r"`failures\[0\]` = -1"):
        evo.tell(dict(answer, failures=np.r_[-1, answer["failures"][1:]]))
    with pytest.raises(InvalidGenomeError, match=r"shape \(10, 6\)"):
        evo.tell(dict(answer, genomes=answer["genomes"][:, :6]))
    bad = answer["genomes"].astype(np.int64)
    bad[0, 4] = 10
    with pytest.raises(InvalidGenomeError, match="gene 5 = 10"):
        evo.tell(dict(answer, genomes=bad))
    with pytest.raises(InvalidParameterError, match="expected a dict"):
        evo.tell([1, 2, 3])
    for seconds in (float("nan"), float("inf"), -1.0):
        with pytest.raises(InvalidParameterError, match="`seconds`"):
            evo.tell(answer, seconds=seconds)
    with pytest.raises(InvalidParameterError, match=r"100 × \(successes − failures\)"):
        evo.tell(dict(answer, fitness=answer["fitness"] + 100))
    # More steps than the trials can take (the generation's total would wrap around).
    with pytest.raises(InvalidParameterError, match=r"`steps`.*at most"):
        evo.tell(dict(answer, steps=np.full(len(answer["steps"]), 2**62, np.int64)))
    with pytest.raises(InvalidParameterError, match=r"`steps\[0\]` = 18446744073709551615"):
        evo.tell(dict(answer, steps=np.full(len(answer["steps"]), 2**64 - 1, np.uint64)))
    # Nothing was consumed by the refusals.
    assert evo.generation == 1
    evo.tell(answer, seconds=0.5)
    assert evo.generation == 2
    # What was told is a checkpoint that resumes.
    assert Evolution.from_checkpoint(evo.checkpoint()).generation == 2


def test_bad_genomes_are_named() -> None:
    settings = Evolution(trials=2).settings_toml
    with pytest.raises(InvalidGenomeError, match="6 genes"):
        evaluate_genomes(["000784"], settings)
    with pytest.raises(InvalidGenomeError, match="dtype float64"):
        evaluate_genomes(np.zeros((2, 7)), settings)
    with pytest.raises(InvalidGenomeError, match=r"gene 1 = 2\b"):
        evaluate_genomes([[2, 0, 0, 0, 0, 0, 0]], settings)
    with pytest.raises(InvalidGenomeError, match="does not fit"):
        evaluate_genomes([[2**70, 0, 0, 0, 0, 0, 0]], settings)
    huge = np.array([[2**63, 0, 0, 0, 0, 0, 0]], dtype=np.uint64)  # not wrapped to -2**63
    with pytest.raises(InvalidGenomeError, match="does not fit"):
        evaluate_genomes(huge, settings)
    for raw in (b"0007845", bytearray(b"0007845")):  # not read as the codes 48, 48, …
        with pytest.raises(InvalidGenomeError, match=re.escape(repr(raw))):
            evaluate_genomes(raw, settings)
    with pytest.raises(InvalidParameterError, match="TOML"):
        evaluate_genomes(["0007845"], None)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="invalid evolve settings"):
        evaluate_genomes(["0007845"], "[ga]\npopulation = 0\n")


def test_bad_ga_arguments_are_named() -> None:
    with pytest.raises(InvalidParameterError, match="population"):
        Evolution(population=0)
    with pytest.raises(InvalidParameterError, match="crossover"):
        Evolution(crossover=2)


def test_the_run_classes_are_the_native_ones_and_name_a_bad_argument(tmp_path) -> None:
    assert Evolution is twolink_ve._core.Evolution and RunDir is twolink_ve._core.RunDir
    evo = Evolution(**SMALL, trials=TRIALS, threads=1)
    bad = [
        (lambda: Evolution(threads=-1), r"`threads` = -1"),
        (lambda: Evolution(threads=2000), r"`threads` = 2000: expected .*0 to 1024"),
        (lambda: Evolution(trials=2.5), r"`trials` = 2.5"),
        (lambda: Evolution(seed=True), r"`seed` = True"),
        (lambda: Evolution.from_settings(3), r"settings int: expected the TOML text"),
        (lambda: Evolution.from_checkpoint([1]), r"checkpoint list: expected its JSON text"),
        (lambda: RunDir.create(tmp_path / "a", "evo"), r"evolution str"),
        (lambda: RunDir.create(tmp_path / "b", evo, unique=1), r"unique 1: expected True"),
        (lambda: RunDir.create(3, evo), r"path 3: expected a path"),
        (lambda: evo.run(run_dir="x"), r"run_dir str"),
        (lambda: evo.run(log=3), r"log 3: expected a callable"),
        (lambda: evo.evaluate("0007845", threads="2"), r"`threads` = '2'"),
    ]
    for call, match in bad:
        with pytest.raises(InvalidParameterError, match=match):
            call()
    assert evo.generation == 1 and not (tmp_path / "a").exists()


def test_evaluations_as_plain_lists_tell_what_arrays_tell() -> None:
    a, b = (Evolution(**SMALL, trials=TRIALS, threads=1) for _ in range(2))
    answer = a.evaluate(a.ask())
    plain = {k: v.tolist() for k, v in answer.items()}
    plain["genomes"] = as_text(answer["genomes"])
    assert without_seconds([a.tell(answer)]) == without_seconds([b.tell(plain)])
    lines: list[str] = []
    a.run(log=lines.append)
    assert [line.split(":")[0] for line in lines] == ["generation 2/3", "generation 3/3"]
    with pytest.raises(InvalidParameterError, match="the run is finished"):
        a.step()


def test_a_checkpoint_whose_population_does_not_replay_is_refused(tmp_path) -> None:
    """An edited genome of the population passes every count, but the run's seed does not
    breed it: the folder is refused when opened, not half-written at the next save."""
    evo = Evolution(seed=1, population=6, generations=3, trials=5, threads=1)
    with RunDir.create(tmp_path / "run", evo) as run:
        evo.step()
        run.save_generation(evo)
    cp = json.loads((tmp_path / "run" / "checkpoint.json").read_text())
    cp["population"][0] = [1, 1, 1, 9, 9, 9, 9]
    (tmp_path / "run" / "checkpoint.json").write_text(json.dumps(cp))
    before = {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()}
    with pytest.raises(InvalidParameterError, match="replay"):
        RunDir.open(tmp_path / "run")
    with pytest.raises(InvalidParameterError, match="replay"):
        Evolution.from_checkpoint(json.dumps(cp))
    assert {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()} == before


def test_a_checkpoint_of_the_wrong_type_names_its_field_in_words() -> None:
    cp = json.loads(Evolution(**SMALL, trials=TRIALS, threads=1).checkpoint())
    cp["settings"]["learning"]["trials"] = 4294967296
    with pytest.raises(InvalidParameterError, match=r"`settings.learning.trials`.*whole number"):
        Evolution.from_checkpoint(json.dumps(cp))


def test_a_run_folder_agrees_with_the_run_however_it_was_driven(tmp_path) -> None:
    """A folder made for a run that has begun holds its generations; `finish` after a
    `step` saves that generation first; the folder resumes to the run."""
    evo = Evolution(seed=1, population=4, generations=3, trials=5, threads=1)
    evo.step()
    run = RunDir.create(tmp_path / "begun", evo)
    evo.step()
    run.finish(evo)
    run.close()
    best = json.loads((tmp_path / "begun" / "best.json").read_text())
    run, again = RunDir.open(tmp_path / "begun")
    run.close()
    assert again.generation == evo.generation == best["generation"] + 1 == 3
    assert without_seconds(again.history()) == without_seconds(evo.history())
    rows = (tmp_path / "begun" / "generations.csv").read_text().splitlines()
    assert len(rows) == 1 + 2


def test_another_runs_folder_is_refused_before_a_generation_is_learned(tmp_path) -> None:
    other = Evolution(seed=9, population=4, generations=3, trials=5, threads=1)
    run = RunDir.create(tmp_path / "other", other)
    evo = Evolution(seed=1, population=4, generations=3, trials=5, threads=1)
    with pytest.raises(InvalidParameterError, match="another run"):
        evo.run(run_dir=run)
    assert evo.generation == 1


def test_a_finished_run_asks_for_nothing() -> None:
    evo = Evolution(seed=1, population=4, generations=1, trials=5, threads=1)
    evo.run()
    assert evo.finished and evo.ask().shape == (0, 7)


def test_merge_evaluations_takes_every_form_tell_takes_and_names_a_bad_part() -> None:
    evo = Evolution(**SMALL, trials=TRIALS, threads=1)
    answer = evo.evaluate(evo.ask())
    as_strings = {**answer, "genomes": as_text(answer["genomes"][:2])}
    as_strings = {k: (v if k == "genomes" else v[:2]) for k, v in as_strings.items()}
    rest = {k: v[2:] for k, v in answer.items()}
    merged = merge_evaluations([as_strings, rest])
    assert merged["genomes"].shape == (len(answer["genomes"]), 7)
    evo.tell(merged)
    for parts, match in [
        (None, "expected a sequence"),
        (answer, "expected a sequence"),
        ([answer, {**answer, "fitness": 3}], r"evaluations\[1\]: invalid `fitness`"),
        ([{**answer, "steps": answer["steps"][:1]}], r"evaluations\[0\]: invalid `steps`"),
        ([{**answer, "genomes": answer["genomes"][:, :6]}], r"shape \(10, 6\)"),
        ([{**answer, "genomes": b"0007845"}], "invalid genome b'0007845'"),
        ([{**answer, "steps": answer["steps"].astype(np.uint64) + 2**63}], "= 922337203685477"),
    ]:
        with pytest.raises(TwoLinkError, match=match):
            merge_evaluations(parts)


def test_a_checkpoint_key_it_does_not_know_is_refused_by_name() -> None:
    evo = Evolution(**SMALL, trials=TRIALS, threads=1)
    evo.step()
    cp = json.loads(evo.checkpoint())
    for edit, name in [
        (lambda c: c.update(generatoins=2), "generatoins"),
        (lambda c: c["history"][0].update(colour=1), "history[0].colour"),
    ]:
        bad = copy.deepcopy(cp)
        edit(bad)
        with pytest.raises(InvalidParameterError, match=re.escape(name)):
            Evolution.from_checkpoint(json.dumps(bad))


def test_every_float_of_a_checkpoint_reads_back_bit_for_bit() -> None:
    """Means of populations that divide into no short decimal (6, 7, 9, …) and settings of
    any digits: a checkpoint that did not read its own floats back refused itself."""
    for population in range(2, 13):
        evo = Evolution(population=population, generations=2, trials=20, seed=3)
        evo.step()
        again = Evolution.from_checkpoint(evo.checkpoint())
        assert again.checkpoint() == evo.checkpoint(), population
        assert pickle.loads(pickle.dumps(evo)).history() == evo.history()
    rates = np.random.default_rng(0).random(200)
    for rate in rates:
        evo = Evolution(mutation=float(rate), population=2, generations=1, trials=1)
        assert Evolution.from_checkpoint(evo.checkpoint()).settings_toml == evo.settings_toml


def test_a_set_or_a_mapping_is_no_sequence_of_genomes_or_figures() -> None:
    """They iterate in no order of the genomes (a dict as its keys), so the figures would
    be paired with the wrong genomes; they are refused as text is."""
    evo = Evolution(**SMALL, trials=TRIALS, threads=1)
    answer = evo.evaluate(evo.ask())
    as_set = {"".join(map(str, g)) for g in answer["genomes"]}
    as_dict = {i: int(s) for i, s in enumerate(answer["steps"])}
    for bad in ({**answer, "genomes": as_set}, {**answer, "steps": as_dict}):
        for call in (evo.tell, lambda b: merge_evaluations([b])):
            with pytest.raises(InvalidParameterError, match="expected"):
                call(bad)
    with pytest.raises(InvalidParameterError):
        twolink_ve.trainers.evaluate_genomes(as_set, evo.settings_toml)
    evo.tell(answer)


def test_learning_is_a_keyword_as_it_is_a_flag() -> None:
    held = Evolution(learning="off", population=6, generations=1, trials=5, threads=1)
    assert 'learning = "off"' in held.settings_toml
    assert all(g[2] == 0 for g in held.population())
    for bad in ("sometimes", 1, None.__class__):
        with pytest.raises(InvalidParameterError, match=r"`learning`.*free, off or on"):
            Evolution(learning=bad)


@pytest.mark.parametrize("threads", [-1, 1025, 5000, 2.5, True, "2"])
def test_a_local_executor_refuses_a_bad_thread_count_when_made(threads) -> None:
    # Made, not at its first generation: a run folder created next must not be left behind.
    from twolink_ve.evolve import LocalExecutor

    with pytest.raises(InvalidParameterError, match=r"threads .*from 0 to 1024"):
        LocalExecutor(threads=threads)
    assert LocalExecutor(threads=1024).threads == 1024
