"""Python access to the native trainers (``twolink-trainers``): the same code paths as the
``evolve`` binary, run with the GIL released, returning plain data."""

from __future__ import annotations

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


def evaluate_genome(
    genome: Any, *, trials: int = 20_000, seed: int = 0, **kwargs: Any
) -> dict[str, Any]:
    """The GA's fitness of ``genome``: one learning run from an empty table (see :func:`learn`)."""
    return learn(Genome.parse(genome).env_kwargs()["genome"], trials=trials, seed=seed, **kwargs)


def evolve(*args: Any, **kwargs: Any) -> Any:
    """The genetic algorithm (Table 6) with a per-generation callback."""
    fn = getattr(_core, "evolve", None)
    if fn is None:
        raise NotImplementedError("the native GA is not bound yet")
    return fn(*args, **kwargs)
