"""Type stubs of the native module ``twolink_ve._core`` (the PyO3 binding crate)."""

from collections.abc import Callable, Sequence
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

__version__: str
TORQUE_LIMIT: float
BIN_EDGES: list[float]
PARALLEL_MIN: int

class TwoLinkError(Exception): ...
class InvalidParameterError(TwoLinkError, ValueError): ...
class InvalidGenomeError(InvalidParameterError): ...
class InvalidActionError(TwoLinkError, ValueError): ...
class InvalidStateError(TwoLinkError, ValueError): ...
class InternalError(TwoLinkError, RuntimeError): ...

Snapshot = tuple[list[float], int, int, bool, str]

class CoreEnv:
    def __init__(
        self,
        *,
        stiffness: tuple[float, float] = (0.0, 0.0),
        damping: tuple[float, float] = (0.0, 0.0),
        angles: bool = True,
        rates: bool = True,
        obs_mode: str = "discrete",
        actions: str = "table8",
        integrator: str = "semi-implicit-euler",
        dt: float = 0.001,
        max_steps: int = 10_000,
        frame_skip: int = 1,
        start_noise: float = 0.0,
    ) -> None: ...
    def seed(self, seed: int) -> None: ...
    def reset(self) -> tuple[Any, dict[str, Any]]: ...
    def reset_to(self, state: Sequence[float] | npt.ArrayLike) -> tuple[Any, dict[str, Any]]: ...
    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]: ...
    def render(self, width: int = 500, height: int = 500) -> npt.NDArray[np.uint8]: ...
    @property
    def state(self) -> npt.NDArray[np.float64]: ...
    @property
    def time(self) -> float: ...
    @property
    def has_reset(self) -> bool: ...
    @property
    def obs_width(self) -> int: ...
    @property
    def obs_nvec(self) -> list[int]: ...
    @property
    def obs_bounds(self) -> list[tuple[float, float]]: ...
    @property
    def observed_names(self) -> list[str]: ...
    @property
    def n_actions(self) -> int | None: ...
    @property
    def torque_table(self) -> list[tuple[float, float]] | None: ...
    @property
    def body(self) -> tuple[float, float, float, float]: ...
    def snapshot(self) -> Snapshot: ...
    def restore(self, snapshot: Snapshot) -> None: ...
    def __copy__(self) -> CoreEnv: ...
    def __deepcopy__(self, memo: Any) -> CoreEnv: ...

class CoreBatch:
    def __init__(
        self,
        num_envs: int,
        *,
        stiffness: npt.NDArray[np.float64],
        damping: npt.NDArray[np.float64],
        angles: bool = True,
        rates: bool = True,
        obs_mode: str = "discrete",
        actions: str = "table8",
        integrator: str = "semi-implicit-euler",
        dt: float = 0.001,
        max_steps: int = 10_000,
        frame_skip: int = 1,
        start_noise: float = 0.0,
        threads: int = 1,
    ) -> None: ...
    def reset(self, seeds: npt.NDArray[np.uint64] | None, obs: npt.NDArray[Any]) -> None: ...
    def step(
        self,
        actions: npt.NDArray[Any],
        obs: npt.NDArray[Any],
        reward: npt.NDArray[np.float64],
        terminated: npt.NDArray[np.bool_],
        truncated: npt.NDArray[np.bool_],
    ) -> None: ...
    def reset_states(self, states: npt.NDArray[np.float64], obs: npt.NDArray[Any]) -> None: ...
    def reset_to(self, index: int, state: Sequence[float] | npt.ArrayLike) -> None: ...
    def set_body(
        self, index: int, stiffness: tuple[float, float], damping: tuple[float, float]
    ) -> None: ...
    def states(self) -> npt.NDArray[np.float64]: ...
    def times(self) -> npt.NDArray[np.float64]: ...
    def bodies(self) -> npt.NDArray[np.float64]: ...
    def render(self, index: int, width: int = 500, height: int = 500) -> npt.NDArray[np.uint8]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def threads(self) -> int: ...
    @property
    def obs_width(self) -> int: ...
    @property
    def obs_nvec(self) -> list[int]: ...
    @property
    def n_actions(self) -> int | None: ...
    @property
    def obs_bounds(self) -> list[tuple[float, float]]: ...

def genome_phenotype(
    genome: str | Sequence[int],
) -> tuple[
    list[int], bool, bool, Literal["table5", "none"], tuple[float, float], tuple[float, float]
]: ...
def learn(
    *,
    stiffness: tuple[float, float] = (0.0, 0.0),
    damping: tuple[float, float] = (0.0, 0.0),
    angles: bool = True,
    rates: bool = True,
    actions: str = "table8",
    alpha: float = 0.5,
    gamma: float = 0.9999,
    epsilon: float = 0.01,
    trials: int = 20_000,
    dt: float = 0.001,
    max_steps: int = 10_000,
    integrator: str = "semi-implicit-euler",
    seed: int = 0,
    record: bool = False,
) -> dict[str, Any]: ...
def evaluate_genome(
    genome: str | Sequence[int],
    *,
    run_seed: int = 0,
    alpha: float = 0.5,
    gamma: float = 0.9999,
    epsilon: float = 0.01,
    trials: int = 20_000,
    dt: float = 0.001,
    max_steps: int = 10_000,
    integrator: str = "semi-implicit-euler",
    record: bool = False,
) -> dict[str, Any]: ...
def evolve(
    *,
    seed: int = 0,
    population: int = 100,
    generations: int = 100,
    crossover: float = 0.3,
    mutation: float = 0.1,
    elitism: int = 0,
    alpha: float = 0.5,
    gamma: float = 0.9999,
    epsilon: float = 0.01,
    trials: int = 20_000,
    dt: float = 0.001,
    max_steps: int = 10_000,
    integrator: str = "semi-implicit-euler",
    threads: int = 0,
    callback: Callable[[dict[str, Any]], bool | None] | None = None,
) -> dict[str, Any]: ...
