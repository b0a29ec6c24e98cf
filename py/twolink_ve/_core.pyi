"""Type stubs of the native module ``twolink_ve._core`` (the PyO3 binding crate)."""

import os
import pathlib
from collections.abc import Callable, Sequence
from typing import Any, Literal, TypedDict, final

import numpy as np
import numpy.typing as npt
from typing_extensions import Unpack

__version__: str
TORQUE_LIMIT: float
BIN_EDGES: list[float]
IN_USE: str
"""The message of a call on an env that another thread is inside."""
PARALLEL_MIN: int

class TwoLinkError(Exception): ...
class InvalidParameterError(TwoLinkError, ValueError): ...
class InvalidGenomeError(InvalidParameterError): ...
class InvalidActionError(TwoLinkError, ValueError): ...
class InvalidStateError(TwoLinkError, ValueError): ...
class InternalError(TwoLinkError, RuntimeError): ...

_Snapshot = tuple[list[float], int, int, bool, str]
_StrPath = str | os.PathLike[str]

# The names of the core's options (an unknown one raises InvalidParameterError).
_ObsMode = Literal["discrete", "index", "continuous"]
_Actions = Literal["table8", "table5", "none", "continuous"]
_Integrator = Literal["semi-implicit-euler", "euler", "rk4"]

class _EnvOptions(TypedDict, total=False):
    """The options of every env constructor besides the body (None: the core's default)."""

    angles: bool | None
    rates: bool | None
    obs_mode: _ObsMode | None
    actions: _Actions | None
    integrator: _Integrator | None
    dt: float | None
    max_steps: int | None
    frame_skip: int | None
    start_noise: float | None

class _Defaults(TypedDict):
    stiffness: tuple[float, float]
    damping: tuple[float, float]
    angles: bool
    rates: bool
    obs_mode: _ObsMode
    actions: _Actions
    integrator: _Integrator
    dt: float
    max_steps: int
    max_time: float
    frame_skip: int
    start_noise: float
    alpha: float
    gamma: float
    epsilon: float
    trials: int

class _Info(TypedDict):
    """``info`` of the single env after a reset or a step, as ``TwoLinkVEEnv`` states it."""

    state: npt.NDArray[np.float64]
    time: float
    outcome: int

def _panic_for_tests() -> None:
    """Panics inside the binding's panic guard: raises InternalError."""

def defaults() -> _Defaults:
    """The core's default of every env and learner argument, for the Python signatures to read
    (``max_time`` is ``max_steps · dt``, s); a new dict on every call."""

class _Layout(TypedDict):
    """What the Python envs build their spaces and rates from."""

    obs_mode: _ObsMode
    dt: float
    """Simulated time of one env step, ``dt · frame_skip`` (s)."""
    obs_width: int
    obs_nvec: list[int]
    """Exclusive upper bounds of integer observations."""
    n_actions: int | None
    """Discrete actions, or None for torques."""

@final
class CoreEnv:
    """One simulated arm with the task, as the Gymnasium env drives it."""

    def __new__(
        cls,
        *,
        stiffness: tuple[float, float] | None = None,
        damping: tuple[float, float] | None = None,
        **options: Unpack[_EnvOptions],
    ) -> CoreEnv: ...
    def seed(self, seed: int) -> None: ...
    def reset(self) -> tuple[Any, _Info]: ...
    def reset_to(self, state: Sequence[float] | npt.ArrayLike) -> tuple[Any, _Info]: ...
    def step(self, action: Any) -> tuple[Any, float, bool, bool, _Info]: ...
    def render(self, width: int = ..., height: int = ...) -> npt.NDArray[np.uint8]: ...
    @property
    def state(self) -> npt.NDArray[np.float64]: ...
    @property
    def time(self) -> float: ...
    @property
    def layout(self) -> _Layout: ...
    @property
    def obs_bounds(self) -> list[tuple[float, float]]: ...
    @property
    def torque_table(self) -> list[tuple[float, float]] | None: ...
    @property
    def body(self) -> tuple[float, float, float, float]: ...
    def snapshot(self) -> _Snapshot: ...
    def restore(self, snapshot: _Snapshot | Any) -> None: ...

_BatchSnapshot = tuple[
    npt.NDArray[np.float64], npt.NDArray[np.uint32], npt.NDArray[np.uint64], npt.NDArray[np.bool_]
]

@final
class CoreBatch:
    """Many arms stepped together with next-step autoreset."""

    def __new__(
        cls,
        num_envs: int,
        *,
        stiffness: npt.ArrayLike | None = None,
        damping: npt.ArrayLike | None = None,
        max_episode_steps: int | None = None,
        threads: int | None = None,
        **options: Unpack[_EnvOptions],
    ) -> CoreBatch: ...
    def step(
        self,
        actions: npt.NDArray[Any],
        obs: npt.NDArray[Any],
        reward: npt.NDArray[np.float64],
        terminated: npt.NDArray[np.bool_],
        truncated: npt.NDArray[np.bool_],
    ) -> None: ...
    def reset_to(self, index: int, state: Sequence[float] | npt.ArrayLike) -> None: ...
    def set_body(
        self, index: int, stiffness: tuple[float, float], damping: tuple[float, float]
    ) -> None: ...
    def states(self) -> npt.NDArray[np.float64]: ...
    def times(self) -> npt.NDArray[np.float64]: ...
    def bodies(self) -> npt.NDArray[np.float64]: ...
    def render(self, index: int, width: int = ..., height: int = ...) -> npt.NDArray[np.uint8]: ...
    def reset_some(
        self,
        mask: npt.NDArray[np.bool_],
        seeds: npt.NDArray[np.uint64] | None,
        obs: npt.NDArray[Any],
        init: npt.ArrayLike | None = None,
    ) -> None: ...
    def fill_info(
        self,
        terminated: npt.NDArray[np.bool_] | None,
        state: npt.NDArray[np.float64],
        time: npt.NDArray[np.float64],
        outcome: npt.NDArray[np.int64],
    ) -> None: ...
    def snapshot(self) -> _BatchSnapshot: ...
    def restore(
        self,
        states: npt.NDArray[np.float64],
        steps: npt.NDArray[np.uint32],
        rngs: npt.NDArray[np.uint64],
        pending: npt.NDArray[np.bool_],
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def threads(self) -> int: ...
    @property
    def layout(self) -> _Layout: ...
    @property
    def obs_bounds(self) -> list[tuple[float, float]]: ...

def max_steps(max_time: float, dt: float) -> int: ...
def image_size(size: tuple[int, int]) -> tuple[int, int]:
    """An image size ``(width, height)`` in pixels, each checked by the core (16 to 4096)."""

def genome_phenotype(
    genome: str | Sequence[int],
) -> tuple[
    list[int], bool, bool, Literal["table5", "none"], tuple[float, float], tuple[float, float]
]: ...

_LearnActions = Literal["table8", "table5", "none"]

class _Report(TypedDict, total=False):
    """What a learning run returns, as ``twolink_ve.learn`` states it (``evaluate_genome``
    adds ``genome``, its seven digits)."""

    fitness: int
    successes: int
    failures: int
    timeouts: int
    steps: int
    """Env steps simulated."""
    outcomes: npt.NDArray[np.uint8]
    lengths: npt.NDArray[np.uint32]
    greedy: dict[str, npt.NDArray[Any]]
    last_trial: dict[str, npt.NDArray[np.float64]] | None
    genome: str

class _LearnOptions(TypedDict, total=False):
    """The options of every learning run (None: the trainers' default, Table 2)."""

    alpha: float | None
    gamma: float | None
    epsilon: float | None
    trials: int | None
    dt: float | None
    max_time: float | None
    """The time limit of a trial (s), checked against ``dt``."""
    integrator: _Integrator | None
    record: bool | None

class _LearnRunOptions(_LearnOptions, total=False):
    """``learn``'s options besides the learner's own: its seed and its step budget."""

    seed: int | None
    budget: int | None
    greedy_every: int | None

def learn(
    *,
    stiffness: tuple[float, float] | None = None,
    damping: tuple[float, float] | None = None,
    angles: bool | None = None,
    rates: bool | None = None,
    actions: _LearnActions | None = None,
    **options: Unpack[_LearnRunOptions],
) -> _Report:
    """One Q-learning run from an empty table (by default the paper's comparison learner)."""

def evaluate_genome(
    genome: str | Sequence[int],
    *,
    run_seed: int | None = None,
    **options: Unpack[_LearnOptions],
) -> _Report:
    """The GA's fitness of one genome, exactly as ``evolve`` computes it."""

def parse_run_flags(
    args: list[str], *, prog: str, about: str, after_help: str
) -> dict[str, Any]: ...
def evolve_commands() -> list[tuple[str, str]]:
    """The ``evolve`` binary's commands besides the run: ``(name, description)`` pairs."""

def evolve_command(args: list[str], *, prog: str) -> int:
    """Runs an ``evolve`` command line (``eval``, ``compare``, ``landscape``, …) as the binary
    does; returns its exit code."""

EVALUATION_KEYS: list[str]
"""The keys of an evaluations dict: ``genomes`` (n, 7) and one integer per genome each."""

class _Evaluations(TypedDict):
    genomes: npt.NDArray[np.int64]
    fitness: npt.NDArray[np.int64]
    successes: npt.NDArray[np.int64]
    failures: npt.NDArray[np.int64]
    timeouts: npt.NDArray[np.int64]
    steps: npt.NDArray[np.int64]

class _GenerationRow(TypedDict):
    """A row of ``generations.csv``."""

    generation: int
    mean_fitness: float
    best_fitness: int
    min_fitness: int
    best_genome: str
    learners: int
    """Individuals that learn (gene 3 = 1)."""
    unique_genomes: int
    evaluations: int
    """Genomes evaluated in the generation (not already known)."""
    learning_runs: int
    steps: int
    """Env steps simulated in the generation."""
    seconds: float
    """Wall time (s); the only column that varies between identical runs."""

class _Figures(TypedDict):
    """One genome's figures (``Evolution.best``; ``RunDir.finish`` adds ``generation`` and
    ``seed``)."""

    genome: str
    fitness: int
    successes: int
    failures: int
    timeouts: int
    steps: int

_Genomes = npt.NDArray[np.integer[Any]] | Sequence[str | Sequence[int]] | str

@final
class Evolution:
    """A whole evolution run: the GA of Table 6, the run's fitness cache, the rows of
    ``generations.csv`` and the checkpoint, with the ``evolve`` binary's loop (``run``)."""

    def __new__(
        cls,
        config: _StrPath | None = None,
        *,
        seed: int | None = None,
        population: int | None = None,
        generations: int | None = None,
        crossover: float | None = None,
        mutation: float | None = None,
        elitism: int | None = None,
        learning: Literal["free", "off", "on"] | None = None,
        trials: int | None = None,
        integrator: _Integrator | None = None,
        threads: int | None = None,
    ) -> Evolution:
        """Settings from the TOML file ``config`` (default: the paper's), each keyword given
        overriding it; ``threads`` for ``step`` and ``run`` (0: every core)."""
    @staticmethod
    def from_settings(settings: str, *, threads: int | None = None) -> Evolution:
        """A new run of the TOML text of a run folder's ``config.toml``."""
    @staticmethod
    def from_checkpoint(checkpoint: str | bytes, *, threads: int | None = None) -> Evolution:
        """Continues a run from the JSON text of its checkpoint."""
    def ask(self) -> npt.NDArray[np.uint8]:
        """The genomes of the current generation not known yet, ``(n, 7)``, learners first."""
    def evaluate(self, genomes: _Genomes, *, threads: int | None = None) -> _Evaluations:
        """``evaluate_genomes`` under this run's settings."""
    def tell(
        self, evaluations: _Evaluations | dict[str, Any], *, seconds: float | None = None
    ) -> _GenerationRow:
        """Takes the evaluations of exactly the genomes of ``ask()`` and breeds the next
        generation; ``seconds`` is its wall time."""
    def step(self) -> _GenerationRow:
        """Evaluates the current generation here and breeds the next."""
    def run(
        self,
        evaluate: Callable[[npt.NDArray[np.uint8], int], _Evaluations | dict[str, Any]]
        | None = None,
        *,
        run_dir: RunDir | None = None,
        on_generation: Callable[[_GenerationRow], bool | None] | None = None,
        log: Callable[[str], object] | None = None,
    ) -> None:
        """Runs every generation left, the genomes learned here or by ``evaluate``; the run
        folder saved, ``log`` given the log line and ``on_generation`` the row after each
        (``False`` stops)."""
    def checkpoint(self) -> str:
        """The JSON text of ``checkpoint.json``."""
    def __reduce__(self) -> tuple[Callable[[str], Evolution], tuple[str]]:
        """Pickles (and copies) the run as its checkpoint."""
    def population(self) -> npt.NDArray[np.uint8]:
        """The current generation's genomes, ``(population, 7)``."""
    def history(self) -> list[_GenerationRow]:
        """The rows of the generations done."""
    def best(self) -> _Figures | None:
        """The best individual of the last generation done, or None before the first."""
    @property
    def settings_toml(self) -> str:
        """The run's settings as the text of its ``config.toml``."""
    @property
    def generation(self) -> int:
        """The generation to evaluate next, from 1."""
    @property
    def generations(self) -> int:
        """Generations of the run in all."""
    @property
    def population_size(self) -> int:
        """Individuals per generation."""
    @property
    def trials(self) -> int:
        """Trials per learning run."""
    @property
    def seed(self) -> int:
        """The run's seed."""
    @property
    def finished(self) -> bool:
        """Whether every generation is done."""
    @property
    def threads(self) -> int:
        """Worker threads of ``step`` and ``run``."""
    @property
    def known(self) -> int:
        """Genomes evaluated so far in the run."""

@final
class RunDir:
    """The run folder of ``evolve``, holding its lock until ``close()``; it refuses another
    run's ``Evolution``."""

    @staticmethod
    def create(path: _StrPath, evolution: Evolution, *, unique: bool | None = None) -> RunDir:
        """Creates the folder, its ``config.toml`` and first checkpoint."""
    @staticmethod
    def check(path: _StrPath) -> None:
        """Refuses, creating nothing, a path ``create`` would refuse."""
    @staticmethod
    def open(path: _StrPath, *, threads: int | None = None) -> tuple[RunDir, Evolution]:
        """Opens a run folder and continues its run from the checkpoint."""
    @property
    def path(self) -> pathlib.Path:
        """The folder."""
    @property
    def closed(self) -> bool:
        """Whether ``close()`` was called."""
    def close(self) -> None:
        """Releases the folder's lock (a ``run()`` given the folder holds it until it
        returns)."""
    def __enter__(self) -> RunDir: ...
    def __exit__(self, *_exc: object) -> None: ...
    def save_generation(self, evolution: Evolution) -> None:
        """Writes the checkpoint and ``generations.csv``, each atomically."""
    def finish(self, evolution: Evolution) -> dict[str, Any]:
        """Writes the final files of the generations done so far and returns the figures
        of ``best.json``."""

def evaluate_genomes(
    genomes: _Genomes, settings: str, *, threads: int | None = None
) -> _Evaluations:
    """The GA's fitness of many genomes under a run's settings (the TOML text of its
    ``config.toml``), in the order of ``genomes``."""

def merge_evaluations(parts: Sequence[_Evaluations | dict[str, Any]]) -> _Evaluations:
    """One evaluations dict of several, in the order given, each part read as ``tell`` reads
    evaluations."""
