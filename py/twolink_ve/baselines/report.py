"""``report``: the compare folder's cells aggregated over seeds (:mod:`stats`) into
``report.md``, ``learning_curves.png``, ``profiles.png`` and ``cells.csv``; what each table
and figure shows, the report says itself (:func:`write`). A hand-written ``notes.md`` in the
folder, if present, is copied to the top of the report.
"""

from __future__ import annotations

import io
import math
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from twolink_ve._core import InvalidParameterError
from twolink_ve.baselines import stats
from twolink_ve.baselines.files import write_csv, write_file

__all__ = ["aggregate", "write"]

LABELS_AND_COLORS = {
    "qlearning": ("Q-learning (paper, native)", "#1f77b4"),
    "ppo": ("PPO", "#ff7f0e"),
    "a2c": ("A2C", "#2ca02c"),
    "dqn": ("DQN", "#d62728"),
    "sac": ("SAC (continuous)", "#9467bd"),
    "passive": ("passive body, no learning", "#222222"),
}
"""Per learner: its name in the report and its colour on every panel (its 10 ms row is
drawn dashed in the same colour)."""


def label(row: str) -> str:
    """A row's name in the report: the learner, and its control step when not 1 ms."""
    learner, _, fs = row.partition("-fs")
    return LABELS_AND_COLORS[learner][0] + (f", {fs} ms control step" if fs else "")


def rows(settings: dict[str, Any]) -> list[str]:
    """The report's rows in order: learners at their control steps."""
    return list(settings.get("rows", settings["learners"]))


SEED = 20211206
"""Root of every bootstrap's seed; the rest of a seed names what it resamples."""

WIDE = 0.2
"""An interval of a success rate wider than this (on the 0–1 scale) asks for more seeds."""

TAUS = np.linspace(0.0, 1.0, 101)
"""The success levels of the performance profiles."""


def rng_for(*names: str) -> np.random.Generator:
    """The generator of one statistic, seeded by what it is about (not by the order in which
    the report computes it), so a cell added later changes no other number."""
    return np.random.default_rng([SEED, *(zlib.crc32(n.encode()) for n in names)])


def _finite(values: list[Any]) -> list[float]:
    return [float(v) for v in values if v is not None and not math.isnan(v)]


def _iqm_mean(body: str, learner: str, key: str, values: list[Any]) -> dict[str, Any]:
    x = {body: _finite(values)}
    return {
        "iqm": stats.bootstrap(x, stats.iqm, rng=rng_for(body, learner, key, "iqm")),
        "mean": stats.bootstrap(
            x, lambda a: np.mean(a, axis=-1), rng=rng_for(body, learner, key, "mean")
        ),
        "n": len(x[body]),
    }


def censored_median(values: list[int | None]) -> tuple[float | None, int]:
    """Median with None as +∞, and the number of values that are not None."""
    reached = sum(v is not None for v in values)
    x = sorted(math.inf if v is None else v for v in values)
    m = float(np.median(x)) if x else math.nan
    return (None if math.isinf(m) or math.isnan(m) else m), reached


def _mean(values: list[Any]) -> float:
    x = _finite(values)
    return float(np.mean(x)) if x else math.nan


def aggregate(cells: list[dict[str, Any]]) -> dict[tuple[str, str], dict[str, Any]]:
    """Per (body, learner): the seeds' scores and their statistics."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for c in cells:
        groups.setdefault((c["body"], c["learner"]), []).append(c)
    out = {}
    for (body, learner), cs in sorted(groups.items()):
        cs = sorted(cs, key=lambda c: c["seed"])
        curves = np.array([c["curve"] for c in cs], dtype=np.float64)  # None: NaN
        final = [c["success_rate"] for c in cs]
        scores = _finite(final)
        greedy = [c["eval_success_rate"] for c in cs]
        out[body, learner] = {
            "n": len(cs),
            "scores": scores,
            "success_rate": _iqm_mean(body, learner, "final", final),
            "no_episode": sum(c["success_rate"] is None for c in cs),
            "eval_success_rate": _iqm_mean(body, learner, "greedy", greedy),
            "first": censored_median([c["steps_to_first_success"] for c in cs]),
            "ninety": censored_median([c["steps_to_90"] for c in cs]),
            "episodes": _mean([c["episodes"] for c in cs]),
            "env_steps": _mean([c["env_steps"] for c in cs]),
            "wall": _mean([c["wall_seconds"] for c in cs]),
            "speed": _mean([c["env_steps_per_s"] for c in cs]),
            "curve_steps": cs[0]["curve_steps"],
            "control_dt": float(cs[0].get("control_dt", 0.001)),
            "curve": stats.curve_iqm(curves, rng=rng_for(body, learner, "curve")),
            "profile": stats.profile({body: scores}, TAUS, rng=rng_for(body, learner, "profile")),
        }
    return out


def _fmt_interval(i: stats.Interval, digits: int = 2) -> str:
    point, lo, hi = i
    if math.isnan(point):
        return "–"
    if lo == hi == point:
        return f"{point:.{digits}f}"
    return f"{point:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def _fmt_steps(v: tuple[float | None, int], n: int) -> str:
    m, reached = v
    if m is None:
        return f"not within budget ({reached}/{n})"
    return f"{m:,.0f} ({reached}/{n})"


def _fmt_num(x: float, digits: int = 0) -> str:
    return "–" if math.isnan(x) else f"{x:,.{digits}f}"


def _success(a: dict[str, Any], key: str) -> str:
    s = a[key]
    if s["n"] == 0:
        return "no episode ended" if key == "success_rate" else "–"
    text = f"{_fmt_interval(s['iqm'])} · {_fmt_interval(s['mean'])}"
    if key == "success_rate" and 0 < a["no_episode"] < a["n"]:
        text += f" (no episode ended in {a['no_episode']} of {a['n']} seeds)"
    return text


def table(agg: dict, settings: dict[str, Any]) -> list[str]:
    lines = []
    for body in settings["bodies"]:
        lines += [
            "",
            f"### Body `{body['name']}`: k = {tuple(body['stiffness'])} N·m/rad, "
            f"c = {tuple(body['damping'])} N·m·s/rad ({body['source']}; genome "
            f"`{body['genome']}`)",
            "",
            "| learner | seeds | success rate at end: IQM · mean [95 % CI] | greedy eval "
            "success: IQM · mean | env steps to first success (seeds) | env steps to 90 % "
            "success (seeds) | episodes | env steps used | wall time (s) | env steps/s |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for learner in rows(settings):
            a = agg.get((body["name"], learner))
            if a is None:
                lines.append(f"| {label(learner)} | 0 | (not run yet) | | | | | | | |")
                continue
            n = a["n"]
            lines.append(
                f"| {label(learner)} | {n} | {_success(a, 'success_rate')} | "
                f"{_success(a, 'eval_success_rate')} | {_fmt_steps(a['first'], n)} | "
                f"{_fmt_steps(a['ninety'], n)} | {_fmt_num(a['episodes'])} | "
                f"{_fmt_num(a['env_steps'])} | {_fmt_num(a['wall'], 1)} | "
                f"{_fmt_num(a['speed'])} |"
            )
    return lines


def _poi(agg: dict, body: str, x: str, y: str) -> stats.Interval:
    """P(a run of row ``x`` beats a run of row ``y``) on ``body``, with its interval: the
    one seeding of it, so the headline and the table agree."""
    return stats.probability_of_improvement(
        {body: agg[body, x]["scores"]},
        {body: agg[body, y]["scores"]},
        rng=rng_for(body, x, y, "poi"),
    )


def improvement(agg: dict, settings: dict[str, Any]) -> list[str]:
    """Per body, P(row learner's run beats column learner's run) on the final success rate."""
    lines = []
    learners = [x for x in rows(settings) if x != "passive"]
    for body in settings["bodies"]:
        name = body["name"]
        present = [x for x in learners if (name, x) in agg and agg[name, x]["scores"]]
        if len(present) < 2:
            continue
        lines += [
            "",
            f"**Body `{name}`**: P(row beats column), 95 % CI",
            "",
            "| | " + " | ".join(label(x) for x in present) + " |",
            "|---" * (len(present) + 1) + "|",
        ]
        for x in present:
            row = ["" if x == y else _fmt_interval(_poi(agg, name, x, y)) for y in present]
            lines.append(f"| {label(x)} | " + " | ".join(row) + " |")
    return lines


def wide_cells(agg: dict) -> list[str]:
    """The cells whose IQM interval of the final success rate is wider than ``WIDE``."""
    out = []
    for (body, learner), a in sorted(agg.items()):
        point, lo, hi = a["success_rate"]["iqm"]
        if a["n"] > 1 and not stats.seeds_suffice((point, lo, hi), WIDE):
            out.append(f"`{body}` × {label(learner)} ({a['n']} seeds: {lo:.2f}–{hi:.2f})")
    return out


def tabular_against_deep(agg: dict, settings: dict[str, Any]) -> tuple | None:
    """The headline's pair on the bare arm: the tabular learner and the deep learner with
    the highest IQM final success, their aggregates and P(tabular beats deep), as in the
    table of probabilities of improvement; None if either is missing."""
    deep = [
        (x, agg["bare", x])
        for x in rows(settings)
        if x not in ("passive", "qlearning") and ("bare", x) in agg and agg["bare", x]["scores"]
    ]
    q = agg.get(("bare", "qlearning"))
    if not deep or q is None or not q["scores"]:
        return None
    x, d = max(deep, key=lambda t: (t[1]["success_rate"]["iqm"][0], t[0]))
    return x, q, d, _poi(agg, "bare", "qlearning", x)


def _decided(poi: stats.Interval, other: str) -> str:
    """Whether an interval of P(tabular beats ``other``) decides which is ahead."""
    _, lo, hi = poi
    if lo > 0.5:
        return "the tabular learner is ahead (the interval lies above 0.5)"
    if hi < 0.5:
        return f"{other} is ahead (the interval lies below 0.5)"
    return "not decided (the interval holds 0.5)"


def seeds_to_decide(poi: stats.Interval, n: int) -> float:
    """Seeds per learner at which the interval of ``poi``, narrowing as 1/√n from its
    width at ``n`` seeds, would no longer hold 0.5: an extrapolation at today's spread
    (infinite for a point estimate of exactly 0.5)."""
    point, lo, hi = poi
    gap = abs(point - 0.5)
    half = (point - lo) if point > 0.5 else (hi - point)
    return math.inf if gap == 0 else max(float(n), n * (half / gap) ** 2)


def _duel_seeds(agg: dict, settings: dict[str, Any]) -> list[str]:
    duel = tabular_against_deep(agg, settings)
    if duel is None:
        return []
    deep, q, d, poi = duel
    text = (
        f"The headline's comparison on the bare arm, Q-learning (paper, native) against "
        f"{label(deep)} over {q['n']} and {d['n']} seeds: P(Q-learning beats it) "
        f"{_fmt_interval(poi)}, {_decided(poi, label(deep))}."
    )
    if poi[1] <= 0.5 <= poi[2]:
        need = seeds_to_decide(poi, min(q["n"], d["n"]))
        text += (
            " At today's spread the interval would leave 0.5 "
            + ("at no number of seeds" if math.isinf(need) else f"at about {need:,.0f} seeds")
            + " per learner (it narrows as 1/√n)."
        )
    return ["", text]


def headline(agg: dict, settings: dict[str, Any]) -> list[str]:
    """What the numbers say to the paper's question, read off the aggregates."""
    lines = []
    bare = [(x, agg["bare", x]) for x in rows(settings) if x != "passive" and ("bare", x) in agg]
    evolved = [
        (b["name"], agg[b["name"], "passive"])
        for b in settings["bodies"]
        if b["name"] != "bare" and (b["name"], "passive") in agg
    ]
    if bare:
        best_x, best = max(bare, key=lambda t: (t[1]["success_rate"]["iqm"][0], t[0]))
        if not best["success_rate"]["iqm"][0] > 0:
            lines.append(
                "- On the bare arm no learner ends the budget with any success: every "
                "learner's IQM of the final training success rate is 0."
            )
        else:
            lines.append(
                f"- On the bare arm the best learner at the budget is {label(best_x)}: final "
                f"training success IQM {_fmt_interval(best['success_rate']['iqm'])} over "
                f"{best['n']} seeds."
            )
        duel = tabular_against_deep(agg, settings)
        if duel is not None:
            deep, q, d, poi = duel
            lines.append(
                f"- The paper's tabular learner against the best deep learner on the bare arm, "
                f"{label(deep)}: IQM {_fmt_interval(q['success_rate']['iqm'])} against "
                f"{_fmt_interval(d['success_rate']['iqm'])} over {q['n']} and {d['n']} seeds; "
                f"P(Q-learning beats it) {_fmt_interval(poi)}: {_decided(poi, label(deep))}."
            )
    for name, p in evolved:
        lines.append(
            f"- The `{name}` body alone, with no torque and no learning, succeeds in "
            f"{_fmt_interval(p['success_rate']['mean'])} of its trials."
        )
    horizon = settings.get("evolved_arm_time")
    if bare and evolved and horizon is not None:
        lines += equal_arm_time(dict(bare), float(horizon))
    return lines


def arm_time_curve(a: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """A cell's IQM learning curve against arm time (s): the seeds' rolling success rates
    at each of its points, with the env steps of each point times the control step."""
    return np.asarray(a["curve_steps"], dtype=np.float64) * a["control_dt"], a["curve"][0]


def success_at(a: dict[str, Any], arm_time: float) -> float:
    """The IQM success rate of a cell's curve at its last point within ``arm_time`` seconds
    of arm time (NaN before its first point or where no episode had ended)."""
    t, iqm = arm_time_curve(a)
    within = np.flatnonzero(t <= arm_time * (1 + 1e-9))
    return float(iqm[within[-1]]) if len(within) else math.nan


def arm_time_to(a: dict[str, Any], level: float) -> float | None:
    """The arm time (s) of the first point of a cell's IQM curve at or above ``level``;
    ``None`` if it never gets there within the budget."""
    t, iqm = arm_time_curve(a)
    hit = np.flatnonzero(np.nan_to_num(iqm, nan=-1.0) >= level)
    return float(t[hit[0]]) if len(hit) else None


MATCH = 0.9  # the success level that counts as doing what the evolved body does alone


def equal_arm_time(bare: dict[str, dict[str, Any]], horizon: float) -> list[str]:
    """The paper's question at equal arm time: how the bare arm's learners stand after the
    ``horizon`` seconds the evolved bodies were given, and how much arm time each needs
    before the IQM of its seeds' success rates reaches ``MATCH``."""
    at = {x: success_at(a, horizon) for x, a in bare.items()}
    known = {x: v for x, v in at.items() if not math.isnan(v)}
    lines = []
    where = f"- At equal arm time, the {horizon:g} s the evolved bodies were given"
    if known and max(known.values()) > 0:
        best_x = max(known, key=lambda x: (known[x], x))
        lines.append(
            f"{where}, the best learner on the bare arm, {label(best_x)}, has an IQM "
            f"success rate of {known[best_x]:.2f}"
            + (": no learner on the bare arm matches them." if known[best_x] < MATCH else ".")
        )
    elif known:
        lines.append(
            f"{where}, the IQM success rate of every learner on the bare arm is 0 (the IQM "
            "of its seeds: a single run may stand above it)."
        )
    reach = []
    for x, a in bare.items():
        t = arm_time_to(a, MATCH)
        if t is None:
            budget = arm_time_curve(a)[0][-1]
            reach.append(f"{label(x)} not within its {budget:,.0f} s")
        else:
            reach.append(f"{label(x)} after {t:,.0f} s ({t / horizon:.1f}× theirs)")
    lines.append(
        f"- Arm time until a bare-arm learner's IQM success rate reaches {MATCH * 100:.0f} %: "
        + "; ".join(reach)
        + "."
    )
    return lines


def _budget(settings: dict[str, Any]) -> str:
    if settings.get("arm_time") is None:
        return f"{settings['budget']:,} env steps of 1 ms"
    per = "".join(f", {k} {v:g} s" for k, v in settings["arm_time_for"].items())
    evolved = settings.get("evolved_arm_time")
    text = f"bare arm {settings['arm_time']:g} s of arm time{per}"
    return text + (f"; evolved bodies {evolved:g} s" if evolved is not None else "")


def _style(row: str) -> dict[str, Any]:
    learner, _, fs = row.partition("-fs")
    color = LABELS_AND_COLORS[learner][1]
    if learner == "passive":
        return {"color": color, "linestyle": ":", "linewidth": 2.0}
    return {"color": color, "linestyle": "--" if fs else "-", "linewidth": 1.4}


def plot(agg: dict, settings: dict[str, Any], path: Path, *, profiles: bool = False) -> None:
    """One panel per body and one legend under them, the file written without a timestamp:
    IQM learning curves against arm time with bootstrap bands (on the bare arm, the arm time
    the evolved bodies were given is marked), or with ``profiles`` the performance profiles,
    the fraction of runs whose final success rate is above each level, with bootstrap bands."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [b["name"] for b in settings["bodies"]]
    size = (5.2 * len(names), 4.4 if profiles else 4.6)
    fig, axes = plt.subplots(1, len(names), figsize=size, squeeze=False)
    handles: dict[str, Any] = {}
    horizon = settings.get("evolved_arm_time")
    for ax, body in zip(axes[0], names, strict=True):
        for learner in rows(settings):
            a = agg.get((body, learner))
            if a is None or (profiles and not a["scores"]):
                continue
            x = TAUS if profiles else arm_time_curve(a)[0]
            mid, lo, hi = a["profile" if profiles else "curve"]
            steps = "steps-post" if profiles else "default"
            (line,) = ax.plot(x, mid, drawstyle=steps, **_style(learner))
            handles.setdefault(learner, line)
            if a["n"] > 1:
                ax.fill_between(
                    x,
                    lo,
                    hi,
                    step="post" if profiles else None,
                    color=line.get_color(),
                    alpha=0.12,
                    linewidth=0,
                )
        if not profiles:
            ax.axhline(MATCH, color="0.6", linewidth=0.8, zorder=0)
        if not profiles and body == "bare" and horizon is not None:
            ax.axvline(horizon, color="0.4", linewidth=0.8, linestyle="-.", zorder=0)
            ax.annotate(
                "evolved bodies' budget",
                (horizon, 0.5),
                xytext=(4, 0),
                textcoords="offset points",
                fontsize=7,
                color="0.3",
                rotation=90,
                va="center",
            )
        ax.set_title(f"body: {body}")
        ax.set_xlabel("success rate at the end, τ" if profiles else "arm time (s)")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    if profiles:
        axes[0][0].set_ylabel("fraction of runs with success rate > τ")
        fig.suptitle("Performance profiles over seeds, with 95 % bootstrap bands", fontsize=10)
    else:
        axes[0][0].set_ylabel(f"success rate (last {settings['success_window']} episodes)")
        fig.suptitle(
            f"TwoLinkVE-v0: training success, IQM over {_seed_counts(settings)} seeds"
            " with 95 % bootstrap band (grey line: 90 %); " + _budget(settings),
            fontsize=10,
        )
    present = [x for x in rows(settings) if x in handles]
    if present:  # none when no trial ended within the budget: nothing was drawn
        fig.legend(
            [handles[x] for x in present],
            [label(x) for x in present],
            loc="lower center",
            ncol=min(5, len(present)),
            fontsize=8,
            frameon=False,
        )
    rows_of_legend = -(-len(present) // 5)
    fig.tight_layout(rect=(0, 0.06 * rows_of_legend, 1, 1))
    png = io.BytesIO()
    fig.savefig(png, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    write_file(path, png.getvalue())


def _seed_counts(settings: dict[str, Any]) -> str:
    """The seeds per cell in words: ``5``, or ``5–10`` where some cells have more."""
    counts = [settings["seeds"], *settings.get("seeds_for", {}).values()]
    lo, hi = min(counts), max(counts)
    return f"{lo}" if lo == hi else f"{lo}–{hi}"


def _more_seeds(settings: dict[str, Any]) -> str:
    """The cells given their own number of seeds, in words (empty if none)."""
    more = settings.get("seeds_for", {})
    if not more:
        return ""

    def cell(key: str) -> str:
        body, _, row = key.rpartition(":")
        return f"`{body}` × {label(row)}" if body else f"{label(row)} on every body"

    return "; " + ", ".join(f"{n} for {cell(k)}" for k, n in more.items())


def _versions(meta: dict[str, Any]) -> str:
    v = meta["versions"]
    return (
        f"twolink-ve {v.get('twolink-ve')}, stable-baselines3 {v.get('stable-baselines3')}, "
        f"torch {v.get('torch')}, gymnasium {v.get('gymnasium')}, numpy {v.get('numpy')}, "
        f"Python {v.get('python')}; git commit {meta.get('git_commit')}"
    )


def write(out: Path) -> Path:
    """Writes the report files of the compare folder ``out``; returns report.md's path.
    Raises ``InvalidParameterError`` for a folder that is not a compare's or holds no
    finished cell."""
    from twolink_ve.baselines.compare import cells_of, load_cells, read_meta

    out = Path(out)
    meta = read_meta(out)
    settings = meta["settings"]
    cells = load_cells(out, settings)
    expected = len(cells_of(settings))
    if not cells:
        raise InvalidParameterError(
            f"no cell of the compare in {out} is finished (0 of {expected}): run the compare "
            "again, with the same settings, to run them"
        )
    agg = aggregate(cells)
    keys = [
        "body", "learner", "seed", "success_rate", "eval_success_rate",
        "steps_to_first_success", "steps_to_90", "episodes", "successes", "failures",
        "timeouts", "env_steps", "wall_seconds", "env_steps_per_s",
    ]  # fmt: skip
    write_csv(out / "cells.csv", keys, cells)
    try:
        plot(agg, settings, out / "learning_curves.png")
        plot(agg, settings, out / "profiles.png", profiles=True)
        figure = [
            "![learning curves](learning_curves.png)",
            "",
            "![performance profiles](profiles.png)",
        ]
    except ImportError:
        figure = ['(No plot: matplotlib is not installed; `pip install "twolink-ve[baselines]"`.)']
    notes = out / "notes.md"
    m = meta["machine"]
    commands = [line.split("  ", 1)[-1] for line in (out / "command.txt").read_text().splitlines()]
    wide = wide_cells(agg)
    lines = [
        "# TwoLinkVE-v0: today's learners against the paper's, body by body",
        "",
        *([notes.read_text().rstrip(), ""] if notes.exists() else []),
        "## Headline, read off the cells",
        "",
        *headline(agg, settings),
        "",
        "## How this was made",
        "",
        f"- Budget: **{_budget(settings)}** per run (all sub-envs together; a learner at a "
        "10 ms control step takes a tenth of the env steps for the same arm time). Seeds "
        f"0, 1, …: {settings['seeds']} per cell{_more_seeds(settings)} (the passive body "
        f"is deterministic: one run). Cells finished: {len(cells)} of {expected}.",
        f"- Success rate: the fraction of the last {settings['success_window']} *training* "
        "episodes (trials) that ended in success, on the env-step axis; env steps to 90 % "
        f"success: the first point with at least {settings['success_window']} episodes "
        "ended and that rate ≥ 0.9 (`py/twolink_ve/baselines/metrics.py`). Greedy eval "
        "success: for an SB3 learner, its deterministic policy on a separate env at the "
        "end (one episode: start and physics are deterministic), evaluated every "
        + (
            f"{settings['eval_freq']:,} env steps"
            if settings.get("eval_freq") is not None
            else "fifth of each run's budget"
        )
        + " during training.",
        "- Statistics (`py/twolink_ve/baselines/stats.py`): IQM (mean of the middle half of "
        "the seeds) and mean, each with a 95 % percentile bootstrap interval "
        f"({stats.REPS} replicates, seeded, so this file re-renders byte-identically); "
        "probability of improvement P(X > Y) between learners' runs on each body; "
        "performance profiles and IQM learning curves with bootstrap bands. Env steps to "
        "first / 90 % success: median over seeds with seeds that never got there counted "
        "as later than the budget, and (reached/seeds). Machine figures (env steps, wall "
        "time, env steps/s) are means over seeds.",
        f"- Paper's learner: tabular Q-learning (Rust, `twolink_ve.learn`), α = "
        f"{settings['qlearning']['alpha']}, γ = {settings['qlearning']['gamma']}, ε = "
        f"{settings['qlearning']['epsilon']}, Table 4 bins of all four variables, Table 8 "
        "actions, cut at the budget to the step as SB3's runs are (a trial cut there has no "
        "outcome); its greedy column is its table tried with ε = 0 and no learning where SB3 "
        "evaluates its deterministic policy. Its wall time and env steps/s are those of the "
        "learning run itself.",
        '- SB3 learners: raw state (`obs_mode="continuous"`), Table 8 actions (SAC: '
        "continuous torques in ±0.5 N·m), the package's hyperparameter files or `--hyperparams` "
        "(copied into `compare.json` and every run's `config.yml`), stepped through the "
        "native SB3 VecEnv, torch on 1 thread; env steps/s exclude the periodic evaluation. "
        "SB3 may overshoot the budget by part of a rollout: every measure is taken at the "
        "budget exactly.",
        f"- Versions: {_versions(meta)}.",
        *(
            f"- Seeds added later ({', '.join(f'{k} {n}' for k, n in x['seeds_for'].items())}"
            f"; {x['seeds']} per other cell): {_versions(x)}."
            for x in meta.get("added", [])
        ),
        f"- Machine: {m['cpu']}, {m['cores']} cores (shared with other jobs while this ran: "
        f"wall times are indicative), {m['platform']}.",
        "- Command(s) (a resumed run appends its line):",
        "",
        "```",
        *commands,
        "```",
        "",
        "## Results",
        *table(agg, settings),
        "",
        "## Probability of improvement",
        *improvement(agg, settings),
        "",
        "## Are the seeds enough?",
        "",
        (
            f"Every cell's IQM interval is at most {WIDE:g} wide: the seeds suffice for the "
            "differences read here."
            if not wide
            else f"These cells' IQM intervals are wider than {WIDE:g} and call for more "
            "seeds before a difference between them is read: " + "; ".join(wide) + "."
        ),
        *_duel_seeds(agg, settings),
        "",
        *figure,
        "",
        "Per-seed numbers: `cells.csv`; per-cell curves and evaluations: `cells/*.json`.",
        "",
    ]
    path = out / "report.md"
    write_file(path, "\n".join(lines).encode())
    return path
