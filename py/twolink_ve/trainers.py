"""The native trainers (``twolink-trainers``), the ``evolve`` binary's code paths run with the
GIL released and returning plain data: :func:`learn` (one learning run), :func:`evaluate_genome`
and :func:`evaluate_genomes` (the GA's fitness), :class:`Evolution` (a whole GA run) and
:class:`RunDir` (its folder), the last four the native items themselves, which read and
check their arguments."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from twolink_ve import _args, _core
from twolink_ve._core import (
    EVALUATION_KEYS,
    Evolution,
    RunDir,
    evaluate_genome,
    evaluate_genomes,
    merge_evaluations,
)

if TYPE_CHECKING:
    from typing_extensions import Unpack

    from twolink_ve._core import _LearnRunOptions

__all__ = [
    "EVALUATION_KEYS",
    "Evolution",
    "Genome",
    "RunDir",
    "evaluate_genome",
    "evaluate_genomes",
    "learn",
    "merge_evaluations",
    "phenotype",
]


@dataclass(frozen=True)
class Genome:
    """A seven-gene genome (Fig. 3; docs/MODEL.md, the genome) and what it builds (Table 7).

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
    **options: Unpack[_LearnRunOptions],
) -> dict[str, Any]:
    """One Q-learning run of ``trials`` trials from an empty table (equation 3, Table 2).

    The learner is the genome's (``genome=...``) or given by body, ``observe`` and
    ``actions`` (default: the paper's comparison learner). Returns ``fitness`` (equation 4),
    ``successes``, ``failures``, ``timeouts``, ``steps``, ``outcomes`` (uint8 per trial:
    0 timeout, 1 success, 2 failure), ``lengths`` (uint32 per trial, in steps) and, with
    ``record=True``, ``last_trial``: the last trial step by step (``t`` in s, ``state``
    (n, 4), ``tau`` (n, 2) in N·m).

    With ``budget`` (env steps), the run stops after exactly that many steps, as a deep-RL
    library's ``learn(total_timesteps)`` does: a trial cut there has no outcome, and
    ``trials`` only caps the finished ones. With ``greedy_every`` (env steps, needs a
    budget), the table is tried greedily (ε = 0, ties to the lowest action, no learning)
    each time that many more steps have been taken and once at the end, like SB3's
    deterministic evaluation; ``greedy`` then holds ``env_steps``, ``outcomes`` and
    ``lengths`` of those trials. The learning is the same as without a budget: the finished
    trials are the first trials of ``learn(trials=...)`` with the same seed.

    Every option left out (or None) is the trainers' default (Table 2):
    ``trials``, ``alpha``, ``gamma``, ``epsilon``, ``seed`` (0), ``dt`` (s), ``max_time``
    (s), ``integrator``, ``record`` (False), ``budget`` and ``greedy_every`` (None).
    """
    kwargs, _ = _args.learner(
        stiffness=stiffness, damping=damping, genome=genome, observe=observe, actions=actions
    )
    return _core.learn(**kwargs, **options)
