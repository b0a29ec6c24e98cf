"""The Gymnasium environment ``TwoLinkVE-v0``: a thin shell over the native core."""

from __future__ import annotations

import enum
import math
from numbers import Real
from typing import TYPE_CHECKING, Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from twolink_ve import _args, _core
from twolink_ve._core import TORQUE_LIMIT, CoreEnv, InvalidParameterError, InvalidStateError

if TYPE_CHECKING:
    from twolink_ve._core import _Actions, _Integrator, _ObsMode

_D = _args.DEFAULTS

__all__ = ["Outcome", "TwoLinkVEEnv", "make_spaces"]

# The window's refresh rate in the "human" mode unless `render_fps` says otherwise (frames
# per simulated second).
_WINDOW_FPS = 50.0


class Outcome(enum.IntEnum):
    """The codes of ``info["outcome"]``, how the trial stands after a step: a plain ``int``
    (``int64`` arrays on the vector paths) that batches like any number; compare it with
    these names or decode it with ``Outcome(code).name``."""

    RUNNING = 0
    """Neither success nor failure yet (also after a reset)."""
    SUCCESS = 1
    """All four variables in the target box: reward +100, terminated."""
    FAILURE = 2
    """A variable left the allowed box: reward −100, terminated."""


class TwoLinkVEEnv(gym.Env[Any, Any]):
    r"""
    ## Description

    A planar two-link arm moving on a horizontal plane (no gravity), after Yoshioka & Ito
    (References). Each joint may carry a linear spring (stiffness k, rest angle 0) and a
    linear viscous damper (damping c). The task is to bring both joints from q1 = q2 = π/6
    rad, at rest, into the target box around q = q̇ = 0 without leaving the allowed box. The
    paper evolves the body (k, c), what the learner observes and whether it acts; its best
    body (genome ``0007845``) reaches the target with no torque at all.

    The default is the paper's *comparison task* (section VII-4): the bare arm (k = c = 0),
    all four variables observed through the bins of Table 4, and the nine actions of Table 8.

    Dynamics, M(q)·q̈ + h(q, q̇) + K·q + C·q̇ = τ, with M1 = M2 = 3.0 kg, l1 = l2 = 0.1 m,
    lg = l/2 and I = M·l²/12 about the centre of mass:

        M11 = I1 + M1·lg1² + I2 + M2·(l1² + lg2² + 2·l1·lg2·cos q2)
        M12 = M21 = I2 + M2·(lg2² + l1·lg2·cos q2),   M22 = I2 + M2·lg2²
        h1 = −M2·l1·lg2·sin q2·(2·q̇1·q̇2 + q̇2²),     h2 = M2·l1·lg2·sin q2·q̇1²

    integrated with semi-implicit Euler at dt = 0.001 s (RK4 selectable), τ held over a step.
    All physics and task logic run in Rust (``twolink-env-core``), the same code the native
    trainers use; this class only converts.

    ## Action Space

    ``actions="table8"`` (default): ``Discrete(9)``, the joint torques (τ1, τ2) of Table 8
    (N·m):

    | action | τ1   | τ2   |   | action | τ1   | τ2   |   | action | τ1   | τ2   |
    |--------|------|------|---|--------|------|------|---|--------|------|------|
    | 0      | 0    | 0    |   | 3      | 0.3  | 0    |   | 6      | −0.3 | 0    |
    | 1      | 0    | 0.3  |   | 4      | 0.3  | 0.3  |   | 7      | −0.3 | 0.3  |
    | 2      | 0    | −0.3 |   | 5      | 0.3  | −0.3 |   | 8      | −0.3 | −0.3 |

    ``actions="table5"``: ``Discrete(100)``; action a = 10·i1 + i2 sets τ1 = T[i1],
    τ2 = T[i2] with the ten levels of Table 5, T = (−0.5, −0.4, −0.3, −0.2, −0.1, 0.0, 0.1,
    0.2, 0.3, 0.4) N·m (0.5 is absent, as printed).

    ``actions="none"``: ``Discrete(1)``, τ1 = τ2 = 0 (genome gene 3 = 0: the body alone).

    ``actions="continuous"``: ``Box(-0.5, 0.5, (2,), float32)``, the torques (τ1, τ2) in
    N·m; values outside ±0.5 N·m are clipped, NaN or infinite values are rejected.

    ## Observation Space

    ``observe`` selects the variables among (q1, q2, q̇1, q̇2), in that order: ``"all"``
    (default), ``"angles"`` (q1, q2), ``"rates"`` (q̇1, q̇2) or ``"none"``. ``obs_mode``
    selects how they are presented:

    | obs_mode                 | space                                   | content                         |
    |--------------------------|-----------------------------------------|---------------------------------|
    | ``"discrete"`` (default) | ``MultiDiscrete([10] * n)``, int64      | the Table 4 bin of each variable |
    | ``"index"``              | ``Discrete(10 ** n)``                   | the tabular state index          |
    | ``"continuous"``         | ``Box(low, high, (n,), float32)``       | the raw variables (rad, rad/s)   |

    Table 4 bins, the same for angles (rad) and rates (rad/s), each including its lower edge:

    | bin   | 0      | 1          | 2          | 3          | 4          | 5         | 6         | 7         | 8         | 9     |
    |-------|--------|------------|------------|------------|------------|-----------|-----------|-----------|-----------|-------|
    | range | < −0.9 | [−0.9, −0.7) | [−0.7, −0.5) | [−0.5, −0.3) | [−0.3, −0.1) | [−0.1, 0.1) | [0.1, 0.3) | [0.3, 0.5) | [0.5, 0.7) | ≥ 0.7 |

    The state index reads the observed bins, in the order q1, q2, q̇1, q̇2, as the digits of
    a base-10 number, first variable most significant: with all four observed,
    s = 1000·b(q1) + 100·b(q2) + 10·b(q̇1) + b(q̇2) ∈ 0..10 000. With nothing observed the
    index is always 0 (``Discrete(1)``), and the discrete and continuous modes hold one
    constant 0. The continuous Box's bounds are true bounds (nothing is clipped) for every
    integrator and accepted ``dt``: observations before a trial's end lie inside the allowed
    box [−0.9, 0.7), the terminal one leaves it by at most one simulation step, which the
    core bounds from the body, ``dt``, the integrator and the torque limit (with twice the
    margin); for RK4 the bound follows its four stages, which may leave the box, so it
    widens quickly with ``dt`` (bare arm, dt = 1 ms, either integrator: angles within about
    [−0.90, 0.70] rad, rates [−1.6, 1.4] rad/s). A body and ``dt`` whose one step could
    leave the float32 range are refused.

    ## Rewards

    Table 3, for the state after each simulation step: +100 when all four variables lie in
    [−0.1, 0.1) (success); −100 when any q or q̇ is < −0.9 or ≥ 0.7 (failure: the box is
    asymmetric as printed); 0 otherwise. With ``frame_skip`` > 1 the step's reward is the sum
    over its simulation steps.

    ## Starting State

    q1 = q2 = π/6 rad, q̇1 = q̇2 = 0 (Table 2). ``start_noise`` = w adds uniform noise in
    [−w, w] (rad, rad/s) to each of the four, drawn from a native SplitMix64 generator seeded
    from ``self.np_random`` whenever that is new (a seeded or first reset, or a generator
    given to ``env.np_random``). ``reset(options={"init_state": [q1, q2, q̇1, q̇2]})`` starts from
    a given state instead (finite, inside the allowed box −0.9 ≤ x < 0.7; else
    :class:`twolink_ve.InvalidStateError`).

    ## Episode End

    Termination: success or failure (see Rewards). With ``frame_skip`` > 1 the episode ends at
    the first success or failure inside the skip. Truncation: after ``max_time`` simulated
    seconds (default 10 s = 10 000 steps). The registration adds no ``TimeLimit``:
    ``max_time`` is the one length of an episode on every path (pass ``max_episode_steps``
    to ``gym.make`` for a limit of env steps as well).

    ``info`` holds ``"state"`` (the raw state, float64 [q1, q2, q̇1, q̇2], rad and rad/s),
    ``"time"`` (float, simulated seconds since reset) and ``"outcome"`` (an ``int``, a
    :class:`twolink_ve.Outcome` code), after ``reset`` and after every ``step``. Every path
    returns these keys in its library's convention: Gymnasium's vector envs (``SyncVectorEnv``
    and the native ``TwoLinkVEVectorEnv``) as arrays with ``_key`` masks, SB3's vector envs
    as one dict per sub-env. ``step`` before the first ``reset``, and ``step`` after a trial
    ended (terminated, or truncated by ``max_time``) until the next ``reset``, raise
    ``gymnasium.error.ResetNeeded``: past its end the physics would leave the task (and
    within a few thousand steps diverge).

    ## Arguments

    ```python
    import gymnasium as gym
    import twolink_ve
    env = gym.make("TwoLinkVE-v0", genome="0007845", obs_mode="index")
    ```

    | argument      | type                      | default                 | unit / meaning |
    |---------------|---------------------------|-------------------------|----------------|
    | ``render_mode`` | ``str`` or ``None``     | ``None``                | ``"rgb_array"`` or ``"human"`` |
    | ``stiffness`` | ``(float, float)``        | ``(0.0, 0.0)``          | k1, k2 ≥ 0, N·m/rad |
    | ``damping``   | ``(float, float)``        | ``(0.0, 0.0)``          | c1, c2 ≥ 0, N·m·s/rad |
    | ``genome``    | ``str`` or 7 ints         | ``None``                | e.g. ``"0007845"`` or ``"0,0,0,7,8,4,5"``: sets body, ``observe`` and ``actions`` exactly as the GA does (genes 1–3 flags, genes 4–7 c1, c2, k1, k2 = gene/10) |
    | ``observe``   | ``str``                   | ``"all"``               | ``"all"``, ``"angles"``, ``"rates"``, ``"none"`` |
    | ``obs_mode``  | ``str``                   | ``"discrete"``          | ``"discrete"``, ``"index"``, ``"continuous"`` |
    | ``actions``   | ``str``                   | ``"table8"``            | ``"table8"``, ``"table5"``, ``"none"``, ``"continuous"`` |
    | ``integrator`` | ``str``                  | ``"semi-implicit-euler"`` | or ``"euler"`` (the same), ``"rk4"`` |
    | ``dt``        | ``float``                 | ``0.001``               | s, > 0 (see Observation Space for the largest) |
    | ``max_time``  | ``float``                 | ``10.0``                | s, truncation time T_max; ``max_time / dt`` from 1 to 4294967295 steps |
    | ``frame_skip`` | ``int``                  | ``1``                   | simulation steps per env step, ≥ 1 |
    | ``start_noise`` | ``float``               | ``0.0``                 | rad and rad/s, ≥ 0 |
    | ``render_size`` | ``(int, int)``          | ``(500, 500)``          | pixels (width, height), each from 16 to 4096 |
    | ``render_fps`` | ``float`` or ``None``    | ``None``                | frames drawn per simulated second (see Rendering) |

    Bad arguments raise :class:`twolink_ve.InvalidParameterError` (a ``ValueError``) naming
    the value and the allowed range; bad actions raise :class:`twolink_ve.InvalidActionError`.
    A continuous action is anything ``numpy.asarray`` makes two finite numbers of, shape
    (2,): a list, a float32/float64 array of any strides, a torch tensor. An env is not
    shared between threads: a call while another thread is inside one raises
    :class:`twolink_ve.TwoLinkError`. Unpickling checks the pickled state as a reset does.

    ## Rendering

    ``metadata["render_fps"]`` is the env's own rate, 1 / (dt · frame_skip) env steps per
    simulated second (1 000 by default), so a recorder that takes one frame per step
    (Gymnasium's ``RecordVideo``, SB3's ``VecVideoRecorder``, rl-zoo3's ``record_video``)
    plays in real time. A 500 × 500 frame is 750 kB: a 10 s trial at a frame per 1 ms step
    would hold 7.5 GB. With ``render_fps=f``, ``"rgb_array"`` draws a new frame only once
    1/f simulated seconds have passed since the last one (and at each trial's start); in
    between ``render()`` returns the last frame, the same read-only array, which a recorder
    stores as one more reference, not one more image: ``render_fps=25`` holds 250 images
    (about 190 MB at 500 × 500) for a 10 s trial, still played in real time (each image
    repeated). SB3's ``DummyVecEnv`` copies every frame it tiles, so there use a small
    ``render_size`` (or ``frame_skip``), or the native ``NativeVecEnv``, which keeps the
    repeats shared. The ``"human"`` window shows at most ``render_fps`` (default 50) frames
    per simulated second.

    ## Assumptions and corrections

    Where the paper is silent or misprints, this env follows the project's model
    (``docs/MODEL.md``): **the spring acts on the angle** (k·q, printed as k·q̇);
    **the inertia matrix is symmetric** (the q̈1 coefficient of equation (2) is M21, printed
    with I1); **uniform links**, lg = l/2; **thin rods**, I = M·l²/12;
    **semi-implicit Euler** by default; **a trial ends after 10 s** as a truncation;
    **the state index** above.

    ## Version History

    * v0: initial release. Since then, without a change of id (observations, rewards,
      dynamics and episode ends are unchanged, so every learner sees the same task; only the
      side channels did): ``info["outcome"]`` is an integer code (:class:`Outcome`) instead
      of the strings ``"running"``, ``"success"``, ``"failure"``, so that it batches on every
      vector path; ``metadata["render_fps"]`` is the env's own rate instead of 50; the
      ``render_fps`` option.

    ## References

    * Y. Yoshioka and K. Ito, "Role of properties of real world in evolution and learning —
      verification using two-link manipulator that has viscosity and elasticity".
    """

    # Per instance, "render_fps" is 1 / (dt · frame_skip); this is its value at the defaults.
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 1000}

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        stiffness: tuple[float, float] | None = None,
        damping: tuple[float, float] | None = None,
        genome: str | Any | None = None,
        observe: str | None = None,
        obs_mode: _ObsMode = _D["obs_mode"],
        actions: _Actions | None = None,
        integrator: _Integrator = _D["integrator"],
        dt: float = _D["dt"],
        max_time: float = _D["max_time"],
        frame_skip: int = _D["frame_skip"],
        start_noise: float = _D["start_noise"],
        render_size: tuple[int, int] = (500, 500),
        render_fps: float | None = None,
    ) -> None:
        if render_mode is not None:
            _args.choice("render_mode", render_mode, self.metadata["render_modes"])
        kwargs, genes = _args.learner(
            stiffness=stiffness, damping=damping, genome=genome, observe=observe, actions=actions
        )
        kwargs.update(
            obs_mode=obs_mode,
            integrator=integrator,
            dt=dt,
            max_steps=_core.max_steps(max_time, dt),
            frame_skip=frame_skip,
            start_noise=start_noise,
        )
        self._render_size = _core.image_size(render_size)
        self._core_kwargs = kwargs
        self._core = CoreEnv(**kwargs)
        self.genome = genes
        layout = self._core.layout
        self.obs_mode, self.dt = layout["obs_mode"], layout["dt"]
        self.render_mode = render_mode
        self.observation_space, self.action_space = make_spaces(self._core, self.obs_mode)
        self._noise_from: np.random.Generator | None = None  # what seeded the start noise
        self._renderer: Any = None
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / self.dt}
        self._frame_period = frame_period(render_fps)
        self._frame: np.ndarray | None = None  # the last frame drawn ("rgb_array")
        self._frame_time = 0.0
        window_period = self._frame_period or 1.0 / _WINDOW_FPS
        self._frame_every = max(1, round(window_period / self.dt))
        self._since_frame = 0
        self._bind_fast_step()

    def _bind_fast_step(self) -> None:
        # Without a window to refresh, `step` is exactly the native step: bind it on the
        # instance and save a Python frame per step (about a tenth of the cost through
        # gym.make's wrappers). A subclass that overrides `step` keeps its own.
        if self.render_mode != "human" and type(self).step is TwoLinkVEEnv.step:
            self.step = self._core.step  # type: ignore[method-assign]

    # -- Gymnasium API ---------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        # Everything is checked before anything changes: a refused reset leaves the env, and
        # its generator, as they were. A start given draws no noise, so it may come first.
        seed = _args.seed(seed)
        init = _args.init_state(options)
        started = None if init is None else self._core.reset_to(init)
        super().reset(seed=seed)
        # The native generator is seeded from `np_random` when that is new: a seed, the
        # first reset, or a generator given to `env.np_random`.
        if self._noise_from is not self.np_random:
            self._core.seed(int(self.np_random.integers(0, 2**63)))
            self._noise_from = self.np_random
        obs, info = self._core.reset() if started is None else started
        self._since_frame = 0
        self._frame = None
        if self.render_mode == "human":
            self._show()
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        result = self._core.step(action)
        if self.render_mode == "human":
            self._since_frame += 1
            if self._since_frame >= self._frame_every or result[2] or result[3]:
                self._since_frame = 0
                self._show()
        return result

    def render(self) -> np.ndarray | None:
        """An RGB image (``"rgb_array"``) or a window (``"human"``) of the arm: links, joints,
        springs (orange zig-zags) and dampers (purple dashpots) where k, c > 0, and the
        target pose (green, both angles 0)."""
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                'Pass render_mode="rgb_array" or "human" to gym.make("TwoLinkVE-v0", ...).'
            )
            return None
        if self.render_mode == "rgb_array":
            if self._frame_period is None:
                return self._core.render(*self._render_size)
            t = self._core.time
            if self._frame is None or frame_due(t, self._frame_time, self._frame_period):
                self._frame = self._core.render(*self._render_size)
                self._frame.flags.writeable = False
                self._frame_time = t
            return self._frame
        self._show(self._core.render(*self._render_size))
        return None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- helpers ---------------------------------------------------------------------------

    @property
    def state(self) -> np.ndarray:
        """The raw state [q1, q2, q̇1, q̇2] (rad, rad/s), float64 (a copy)."""
        return self._core.state

    @property
    def body(self) -> dict[str, float]:
        """Springs and dampers: k1, k2 (N·m/rad), c1, c2 (N·m·s/rad)."""
        return dict(zip(("k1", "k2", "c1", "c2"), self._core.body, strict=True))

    @property
    def torque_table(self) -> np.ndarray | None:
        """Torques (τ1, τ2) of each discrete action (N·m), or None when continuous."""
        t = self._core.torque_table
        return None if t is None else np.array(t, dtype=np.float64)

    def _show(self, frame: np.ndarray | None = None) -> None:
        if self._renderer is None:
            from twolink_ve.render_human import Window

            self._renderer = Window(self._render_size, 1.0 / (self._frame_every * self.dt))
        self._renderer.show(frame if frame is not None else self._core.render(*self._render_size))

    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        d["_core"] = self._core.snapshot()
        d["_renderer"] = None
        d.pop("step", None)
        return d

    def __setstate__(self, d: dict[str, Any]) -> None:
        # A pickle comes from outside: its settings and its snapshot are checked as a new
        # env's arguments and a reset's state are (a state outside the allowed box, a step
        # count past the time limit or a value of the wrong type is refused).
        if not isinstance(d, dict) or "_core" not in d or "_core_kwargs" not in d:
            raise InvalidStateError(
                "invalid pickled TwoLinkVEEnv: expected the state dict that pickling one gives"
            )
        d = dict(d)
        snapshot = d.pop("_core")
        kwargs = d["_core_kwargs"]
        try:
            core = CoreEnv(**kwargs)
        except TypeError as e:
            raise InvalidStateError(
                f"invalid pickled TwoLinkVEEnv settings {kwargs!r}: {e}"
            ) from None
        core.restore(snapshot)
        self.__dict__.update(d)
        self._core = core
        self._bind_fast_step()


def frame_period(render_fps: Any) -> float | None:
    """Simulated seconds between drawn frames for the ``render_fps`` option (None: every
    call draws)."""
    if render_fps is None:
        return None
    expected = f"invalid parameter `render_fps` = {render_fps!r}: expected a"
    if isinstance(render_fps, bool) or not isinstance(render_fps, Real):
        raise InvalidParameterError(f"{expected} number")
    try:
        fps = float(render_fps)
    except OverflowError:  # an integer too large for a float (e.g. 10**400)
        raise InvalidParameterError(f"{expected} number within the float range") from None
    if not (math.isfinite(fps) and fps > 0):
        raise InvalidParameterError(
            f"{expected} positive number of frames per simulated second, or None"
        )
    return 1.0 / fps


def frame_due(t: float, last: float, period: float) -> bool:
    """Whether a new frame is due at simulated time ``t`` (s), the last drawn at ``last``:
    a period has passed, or a new trial began since."""
    return t < last or t - last >= period * (1 - 1e-9)


def make_spaces(core: Any, obs_mode: str) -> tuple[spaces.Space, spaces.Space]:
    nvec, n_actions = core.layout["obs_nvec"], core.layout["n_actions"]
    if obs_mode == "index":
        obs: spaces.Space = spaces.Discrete(nvec[0])
    elif obs_mode == "discrete":
        obs = spaces.MultiDiscrete(np.array(nvec, dtype=np.int64), dtype=np.int64)
    else:
        lo, hi = np.array(core.obs_bounds, dtype=np.float64).T
        # Rounded outwards so that every float32 observation lies inside.
        low = np.nextafter(lo.astype(np.float32), np.float32(-np.inf))
        high = np.nextafter(hi.astype(np.float32), np.float32(np.inf))
        obs = spaces.Box(low, high, dtype=np.float32)
    if n_actions is None:
        act: spaces.Space = spaces.Box(-TORQUE_LIMIT, TORQUE_LIMIT, shape=(2,), dtype=np.float32)
    else:
        act = spaces.Discrete(n_actions)
    return obs, act
