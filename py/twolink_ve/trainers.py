"""Python access to the native trainers (``twolink-trainers``): the same code paths as the
``evolve`` binary, run with the GIL released, returning plain data."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from twolink_ve import _args, _core

__all__ = ["Genome", "evaluate_genome", "evolve", "learn", "phenotype"]


@dataclass(frozen=True)
class Genome:
    """A seven-gene genome (SPEC §6, Fig. 3) and what it builds (Table 7).

    Parse with ``Genome.parse("0007845")`` or ``Genome.parse("0,0,0,7,8,4,5")`` or from a
    sequence of seven ints; the native parser validates every gene.
    """

    genes: tuple[int, ...]
    """Seven genes: observe angles (0/1), observe rates (0/1), act (0/1), c1, c2, k1, k2 (0..9)."""
    observe: str
    """``"all"``, ``"angles"``, ``"rates"`` or ``"none"``."""
    actions: str
    """``"table5"`` (gene 3 = 1) or ``"none"``."""
    stiffness: tuple[float, float]
    """k1, k2 = gene/10 (N·m/rad)."""
    damping: tuple[float, float]
    """c1, c2 = gene/10 (N·m·s/rad)."""

    @classmethod
    def parse(cls, genome: Any) -> Genome:
        """The genome of a string or a sequence of ints (raises ``InvalidGenomeError``)."""
        if isinstance(genome, Genome):
            return genome
        genes, angles, rates, actions, k, c = _core.genome_phenotype(genome)
        observe = {v: n for n, v in _args.OBSERVE.items()}[(angles, rates)]
        return cls(tuple(genes), observe, actions, tuple(k), tuple(c))

    def __str__(self) -> str:
        return "".join(str(g) for g in self.genes)

    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``gym.make("TwoLinkVE-v0", ...)`` for this genome."""
        return {"genome": str(self)}


def phenotype(genome: Any) -> Genome:
    """Shorthand for :meth:`Genome.parse`."""
    return Genome.parse(genome)


def learn(
    genome: Any = None,
    *,
    stiffness: tuple[float, float] | None = None,
    damping: tuple[float, float] | None = None,
    observe: str | None = None,
    actions: str | None = None,
    trials: int = 20_000,
    alpha: float = 0.5,
    gamma: float = 0.9999,
    epsilon: float = 0.01,
    seed: int = 0,
    dt: float = 0.001,
    max_time: float = 10.0,
    integrator: str = "semi-implicit-euler",
    record: bool = False,
) -> dict[str, Any]:
    """One Q-learning run of ``trials`` trials from an empty table (equation 3, Table 2).

    The learner is the genome's (``genome=...``) or given by body, ``observe`` and
    ``actions`` (default: the paper's comparison learner). Returns ``fitness`` (equation 4),
    ``successes``, ``failures``, ``timeouts``, ``steps``, ``outcomes`` (uint8 per trial:
    0 timeout, 1 success, 2 failure) and, with ``record=True``, ``last_trial``: the last
    trial step by step (``t`` in s, ``state`` (n, 4), ``tau`` (n, 2) in N·m).
    """
    kwargs, _ = _args.resolve(
        stiffness=stiffness,
        damping=damping,
        genome=genome,
        observe=observe,
        obs_mode="index",
        actions=actions,
        integrator=integrator,
        dt=dt,
        max_time=max_time,
        frame_skip=1,
        start_noise=0.0,
    )
    if kwargs["actions"] == "continuous":
        raise _core.InvalidParameterError(
            "invalid actions 'continuous' for Q-learning: expected 'table8', 'table5' or 'none'"
        )
    return _core.learn(
        stiffness=_args.pair("stiffness", kwargs["stiffness"] or (0.0, 0.0)),
        damping=_args.pair("damping", kwargs["damping"] or (0.0, 0.0)),
        angles=kwargs["angles"],
        rates=kwargs["rates"],
        actions=kwargs["actions"],
        alpha=_args.real("alpha", alpha),
        gamma=_args.real("gamma", gamma),
        epsilon=_args.real("epsilon", epsilon),
        trials=_args.integer("trials", trials),
        dt=kwargs["dt"],
        max_steps=kwargs["max_steps"],
        integrator=kwargs["integrator"],
        seed=_args.integer("seed", seed, 0, 2**64 - 1),
        record=bool(record),
    )


def _learning(
    trials: int,
    alpha: float,
    gamma: float,
    epsilon: float,
    dt: float,
    max_time: float,
    integrator: str,
) -> dict[str, Any]:
    dt = _args.real("dt", dt)
    return {
        "alpha": _args.real("alpha", alpha),
        "gamma": _args.real("gamma", gamma),
        "epsilon": _args.real("epsilon", epsilon),
        "trials": _args.integer("trials", trials),
        "dt": dt,
        "max_steps": _args.integer("max_time / dt", round(_args.real("max_time", max_time) / dt)),
        "integrator": _args.choice("integrator", integrator, _args.INTEGRATORS),
    }


def evaluate_genome(
    genome: Any,
    *,
    trials: int = 20_000,
    run_seed: int = 0,
    alpha: float = 0.5,
    gamma: float = 0.9999,
    epsilon: float = 0.01,
    dt: float = 0.001,
    max_time: float = 10.0,
    integrator: str = "semi-implicit-euler",
    record: bool = False,
) -> dict[str, Any]:
    """The GA's fitness of ``genome``, exactly as ``evolve`` computes it: one learning run
    from an empty table, seeded from ``run_seed`` and the genome (a genome that cannot act
    is simulated once and counted ``trials`` times, which is exact). Returns the same
    fields as :func:`learn`, plus ``genome``."""
    return _core.evaluate_genome(
        genome,
        run_seed=_args.integer("run_seed", run_seed, 0, 2**64 - 1),
        record=bool(record),
        **_learning(trials, alpha, gamma, epsilon, dt, max_time, integrator),
    )


def evolve(
    *,
    seed: int = 0,
    population: int = 100,
    generations: int = 100,
    crossover: float = 0.3,
    mutation: float = 0.1,
    elitism: int = 0,
    trials: int = 20_000,
    alpha: float = 0.5,
    gamma: float = 0.9999,
    epsilon: float = 0.01,
    dt: float = 0.001,
    max_time: float = 10.0,
    integrator: str = "semi-implicit-euler",
    threads: int = 0,
    callback: Callable[[dict[str, Any]], bool | None] | None = None,
) -> dict[str, Any]:
    """Runs the simple GA of Table 6 over learning runs (the ``evolve`` binary's run, without
    its files), with the GIL released while a generation is evaluated.

    ``callback(record)`` is called after every generation with a dict: ``generation``,
    ``mean_fitness``, ``best_fitness``, ``min_fitness``, ``best_genome``, ``learners``,
    ``unique_genomes``, ``evaluations``, ``learning_runs``, ``steps``, ``seconds``,
    ``population`` and ``fitness``; returning ``False`` stops the run. Returns
    ``{"history": [record, ...], "best": {...}, "threads": n}``. ``threads=0`` uses one
    thread per core; results do not depend on it.
    """
    if callback is not None and not callable(callback):
        raise _core.InvalidParameterError(f"invalid callback {callback!r}: expected a callable")
    return _core.evolve(
        seed=_args.integer("seed", seed, 0, 2**64 - 1),
        population=_args.integer("population", population, 1, 1 << 20),
        generations=_args.integer("generations", generations, 1, 1 << 20),
        crossover=_args.real("crossover", crossover),
        mutation=_args.real("mutation", mutation),
        elitism=_args.integer("elitism", elitism, 0, 1 << 20),
        threads=_args.integer("threads", threads, 0, 256),
        callback=callback,
        **_learning(trials, alpha, gamma, epsilon, dt, max_time, integrator),
    )
