"""The native vector env: every sub-env stepped in Rust in one call per batch."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Mapping, Sequence
from numbers import Integral
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from twolink_ve import _args, _core
from twolink_ve._core import (
    IN_USE,
    CoreBatch,
    InvalidActionError,
    InvalidParameterError,
    InvalidStateError,
    TwoLinkError,
)
from twolink_ve.env import frame_due, frame_period, make_spaces

if TYPE_CHECKING:
    from twolink_ve._core import _Actions, _Integrator, _ObsMode

_D = _args.DEFAULTS
#: The options of ``reset(options=...)``.
RESET_OPTIONS = ("init_state", "reset_mask")

__all__ = ["TwoLinkVEVectorEnv"]


def _per_env(seed: Any, n: int) -> list[int | None]:
    """The seeds of the sub-envs: ``seed + i`` from one seed (Gymnasium's rule), each its
    own from a list of ``n``, or None for all."""
    if seed is None or isinstance(seed, Integral):
        one = _args.seed(seed)
        return [None if one is None else one + i for i in range(n)]
    if isinstance(seed, (str, bytes, Mapping)) or not isinstance(seed, Iterable):
        raise InvalidParameterError(
            f"invalid seed {seed!r}: expected None, an integer >= 0 or a list of {n} of them"
        )
    per = [_args.seed(s) for s in seed]
    if len(per) != n:
        raise InvalidParameterError(f"invalid seed list of length {len(per)}: expected {n} seeds")
    return per


SNAPSHOT = (
    ("bodies", np.float64),
    ("states", np.float64),
    ("steps", np.uint32),
    ("rngs", np.uint64),
    ("pending", np.bool_),
)
"""The arrays of a pickled vector env beside its Python attributes: each sub-env's body and
what it needs to continue exactly (the core checks their values)."""


def _alone(method: Callable[..., Any]) -> Callable[..., Any]:
    """``method`` holding the env's token, so that no other thread's call lands between its
    native calls."""

    @functools.wraps(method)
    def call(self: TwoLinkVEVectorEnv, *args: Any, **kwargs: Any) -> Any:
        token = self._token
        try:
            token.pop()
        except IndexError:
            raise TwoLinkError(IN_USE) from None
        try:
            return method(self, *args, **kwargs)
        finally:
            token.append(True)

    return call


class TwoLinkVEVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`twolink_ve.TwoLinkVEEnv` stepped natively.

    ``gym.make_vec("TwoLinkVE-v0", num_envs=N, vectorization_mode="vector_entry_point")``
    builds one. Its arguments, spaces, info keys, rendering (``"rgb_array"`` only, per
    sub-env), metadata and errors are the single env's (see its docstring), plus:

    * ``stiffness``, ``damping``: a pair for every sub-env, or arrays of shape
      ``(num_envs, 2)`` giving each sub-env its own body (N·m/rad, N·m·s/rad);
    * ``threads``: threads that share the steps of batches of at least ``PARALLEL_MIN``
      (2048) sub-envs, the calling thread included, from 1 to 256 (default: one per CPU
      this process may use, at most 256). While sharing does not pay (a machine busy with
      other work), steps run on the calling thread alone for a while. Results never depend
      on it;
    * ``copy``: return fresh arrays from ``step``/``reset`` (default ``True``, as Gymnasium's
      vector envs do). With ``copy=False`` the same preallocated arrays are returned and
      overwritten by the next call: fastest, but keep a copy of anything you store;
    * ``max_episode_steps``: env steps before truncation (default: none, the episode ends
      after ``max_time``); the sub-envs truncate at the earlier of this and ``max_time``,
      and, as Gymnasium's ``TimeLimit``, flag the limit's step truncated even when it
      terminates.
    * ``autoreset_mode``: what happens to a sub-env whose trial ended, one of Gymnasium's
      :class:`gymnasium.vector.AutoresetMode` (or its value): ``"NextStep"`` (the default)
      — the next ``step`` ignores its action and returns its reset observation, reward 0
      and both flags false; ``"SameStep"`` — the step that ended it returns the reset
      observation already, with the last one in ``infos["final_obs"]`` and the last infos in
      ``infos["final_info"]`` (masks ``_final_obs``, ``_final_info``); ``"Disabled"`` —
      nothing is reset until ``reset(options={"reset_mask": mask})`` (a bool array, one
      entry per sub-env) resets the masked ones, and stepping an ended sub-env before that
      raises ``gymnasium.error.ResetNeeded``. TorchRL needs ``"SameStep"`` or
      ``"Disabled"``. The mode is ``metadata["autoreset_mode"]`` and ``autoreset_mode``;
    * ``infos``: return the infos (default ``True``), as ``SyncVectorEnv`` of single envs
      does; ``infos=False`` returns ``{}`` (apart from the same-step final observations), a
      little faster.

    Seeds: ``reset(seed=s)`` seeds sub-env i as ``TwoLinkVEEnv.reset(seed=s + i)`` would, so
    the vector env matches N single envs step for step in every autoreset mode. Pickling,
    ``copy.copy`` and ``copy.deepcopy`` make an independent env that continues exactly as
    the original would (noise generators included).

    Actions may come in any memory layout: a Fortran-ordered ``(num_envs, 2)`` array (what
    ``np.array([tau1, tau2]).T`` gives) or a strided view is read row by row, sub-env ``i``
    always getting row ``i``. A reset (``init_state`` rows, seeds, masks) checks everything
    before anything changes, so a refused reset leaves the env as it was.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 1000,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        *,
        stiffness: Any = None,
        damping: Any = None,
        genome: Any = None,
        observe: str | None = None,
        obs_mode: _ObsMode = _D["obs_mode"],
        actions: _Actions | None = None,
        integrator: _Integrator = _D["integrator"],
        dt: float = _D["dt"],
        max_time: float = _D["max_time"],
        max_episode_steps: int | None = None,
        frame_skip: int = _D["frame_skip"],
        start_noise: float = _D["start_noise"],
        threads: int | None = None,
        copy: bool = True,
        render_size: tuple[int, int] = (500, 500),
        render_fps: float | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        infos: bool = True,
    ) -> None:
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise InvalidParameterError(
                f"invalid parameter `autoreset_mode` = {autoreset_mode!r}: expected one of "
                f"{', '.join(repr(m.value) for m in AutoresetMode)} or a gymnasium AutoresetMode"
            ) from None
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
            max_episode_steps=max_episode_steps,
            frame_skip=frame_skip,
            start_noise=start_noise,
            threads=threads,
        )
        self._core = CoreBatch(num_envs, **kwargs)
        self._core_kwargs = kwargs
        # The env's one token: a call of several native calls takes it (list.pop is atomic),
        # and a call from another thread that finds none is refused.
        self._token = [True]
        self.num_envs = n = self._core.num_envs
        self.genome = genes
        layout = self._core.layout
        self.obs_mode, self.dt = layout["obs_mode"], layout["dt"]
        self.render_mode = render_mode
        self.copy = _args.flag("copy", copy)
        self._render_size = _core.image_size(render_size)
        self._frame_period = frame_period(render_fps)
        self._frames: list[Any] | None = None  # per sub-env, its last frame or None
        self._frame_times = np.zeros(n, dtype=np.float64)
        self.single_observation_space, self.single_action_space = make_spaces(
            self._core, self.obs_mode
        )
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        obs_shape = (n,) if self.obs_mode == "index" else (n, layout["obs_width"])
        obs_dtype = np.float32 if self.obs_mode == "continuous" else np.int64
        self._obs = np.zeros(obs_shape, dtype=obs_dtype)
        self._rew = np.zeros(n, dtype=np.float64)
        self._term = np.zeros(n, dtype=np.bool_)
        self._trunc = np.zeros(n, dtype=np.bool_)
        self._continuous = layout["n_actions"] is None
        self._has_reset = False
        self.autoreset_mode = mode
        self.metadata = {
            **type(self).metadata,
            "render_fps": 1.0 / self.dt,
            "autoreset_mode": mode,
        }
        self.infos = _args.flag("infos", infos)
        self._ended = np.zeros(n, dtype=np.bool_)  # sub-envs waiting for a masked reset
        self._info_buffers = (
            np.zeros((n, 4), dtype=np.float64),
            np.zeros(n, dtype=np.float64),
            np.zeros(n, dtype=np.int64),
            np.ones(n, dtype=np.bool_),
        )

    @_alone
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        init = _args.init_state(options, RESET_OPTIONS)
        n = self.num_envs
        options = options or {}
        masked = "reset_mask" in options
        mask = options["reset_mask"] if masked else np.ones(n, np.bool_)
        if masked:
            if (
                not isinstance(mask, np.ndarray)
                or mask.shape != (n,)
                or mask.dtype != np.bool_
                or not mask.any()
            ):
                raise InvalidParameterError(
                    f"invalid reset_mask {mask!r}: expected a NumPy bool array of shape ({n},) "
                    "with at least one true entry"
                )
            if not self._has_reset:
                raise ResetNeeded("Call `reset()` once without a reset_mask first.")
            mask = np.ascontiguousarray(mask)
        # Everything is checked before anything changes: a bad seed, mask or start row leaves
        # the env, and its generator, as they were. Only the masked rows start a trial.
        per, native = _per_env(seed, n), None
        if seed is not None or not self._has_reset:
            # Drawn anew where a seed is given or a sub-env has none yet, else kept (as a
            # single env's reset with seed=None keeps its generator).
            native = self._core.snapshot()[2] if self._has_reset else np.zeros(n, np.uint64)
            for i in np.flatnonzero(mask):
                if per[i] is not None or not self._has_reset:
                    native[i] = int(seeding.np_random(per[i])[0].integers(0, 2**63))
        self._core.reset_some(mask, native, self._obs, init)
        self._ended[mask] = False
        obs = self._obs.copy() if self.copy else self._obs
        if masked:
            return obs, self._masked_infos(None, mask)
        super().reset(seed=per[0] if isinstance(seed, Integral) else None)
        self._has_reset = True
        self._frames = None
        return obs, self._infos(None, fresh=self.copy)

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        # `@_alone` inline: the wrapper would cost a tenth of a small batch's step.
        token = self._token
        try:
            token.pop()
        except IndexError:
            raise TwoLinkError(IN_USE) from None
        try:
            if not self._has_reset:
                raise ResetNeeded("Cannot call `step` before `reset`.")
            a = actions
            # Any layout of an array is read in index order by the core (Fortran order and
            # strided views included); anything else NumPy reads is converted once: integer
            # actions here, torques by the binding, which refuses what is no real number.
            if not self._continuous and (type(a) is not np.ndarray or a.dtype != np.int64):
                try:
                    a = np.asarray(a)
                except (TypeError, ValueError, OverflowError):
                    a = np.asarray(None)
                if a.dtype.kind not in "iu":
                    raise InvalidActionError(
                        f"invalid actions {actions!r}: expected integers, one per sub-env"
                    )
                if a.dtype.kind == "u" and a.size and a.max() > np.iinfo(np.int64).max:
                    # Named as given, not as the negative int64 it would wrap to.
                    raise InvalidActionError(
                        f"invalid actions {actions!r}: expected integers from 0 to "
                        f"{self.single_action_space.n - 1}, one per sub-env"
                    )
                a = a.astype(np.int64)
            if self.copy:
                # Fresh arrays written by the core directly: no copy of the shared ones.
                obs, rew = np.empty_like(self._obs), np.empty_like(self._rew)
                term, trunc = np.empty_like(self._term), np.empty_like(self._trunc)
            else:
                obs, rew, term, trunc = self._obs, self._rew, self._term, self._trunc
            if self.autoreset_mode is AutoresetMode.DISABLED and self._ended.any():
                ended = np.flatnonzero(self._ended).tolist()
                raise ResetNeeded(
                    f"sub-envs {ended} ended and autoreset is disabled: reset them with "
                    "reset(options={'reset_mask': mask}) before the next step"
                )
            self._core.step(a, obs, rew, term, trunc)
            # The default mode is tested first: one more test costs a few per cent of a
            # small batch's step.
            if self.autoreset_mode is AutoresetMode.NEXT_STEP:
                return obs, rew, term, trunc, self._infos(term, fresh=self.copy)
            if self.autoreset_mode is AutoresetMode.DISABLED:
                np.logical_or(term, trunc, out=self._ended)
                return obs, rew, term, trunc, self._infos(term, fresh=self.copy)
            return obs, rew, term, trunc, self._same_step(obs, term, trunc)
        finally:
            token.append(True)

    # -- autoreset and infos ------------------------------------------------------------

    def _infos(self, terminated: np.ndarray | None, *, fresh: bool) -> dict[str, Any]:
        """The Gymnasium vector infos of every sub-env as it is now (``terminated``: the
        flags of the step just taken, for the outcome codes; None after a reset)."""
        if not self.infos:
            return {}
        if fresh:
            n = self.num_envs
            state, time = np.empty((n, 4), dtype=np.float64), np.empty(n, dtype=np.float64)
            outcome, mask = np.empty(n, dtype=np.int64), np.ones(n, dtype=np.bool_)
            masks = (mask, mask.copy(), mask.copy())
        else:
            state, time, outcome, mask = self._info_buffers
            masks = (mask, mask, mask)
        self._core.fill_info(terminated, state, time, outcome)
        return {
            "state": state,
            "_state": masks[0],
            "time": time,
            "_time": masks[1],
            "outcome": outcome,
            "_outcome": masks[2],
        }

    def _masked_infos(self, terminated: np.ndarray | None, mask: np.ndarray) -> dict[str, Any]:
        """Infos of the sub-envs in ``mask`` only, zeros elsewhere (as ``SyncVectorEnv``)."""
        infos = self._infos(terminated, fresh=True)
        for key in ("state", "time", "outcome"):
            if key in infos:
                infos[key][~mask] = 0
                infos[f"_{key}"] = mask.copy()
        return infos

    def _same_step(self, obs: np.ndarray, term: np.ndarray, trunc: np.ndarray) -> dict[str, Any]:
        done = term | trunc
        if not done.any():
            return self._infos(term, fresh=self.copy)
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(done):
            final_obs[i] = obs[i].copy()
        final_info = self._masked_infos(term, done)
        self._core.reset_some(done, None, obs)
        infos = self._infos(None, fresh=self.copy)
        infos.update(
            final_obs=final_obs,
            _final_obs=done,
            final_info=final_info,
            _final_info=done.copy(),
        )
        return infos

    # -- pickling and copies ----------------------------------------------------------

    @_alone
    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        d["_core"] = (self._core.bodies(), self._core.snapshot())
        del d["_token"]
        return d

    def __setstate__(self, d: dict[str, Any]) -> None:
        # A pickle comes from outside: its arrays and settings are checked as a new env's
        # arguments and a reset's states are, before anything is set.
        d = dict(d) if isinstance(d, dict) else {}
        core, kwargs = d.pop("_core", None), d.get("_core_kwargs")
        bodies, snapshot = core if isinstance(core, tuple) and len(core) == 2 else (None, None)
        parts = (bodies, *snapshot) if isinstance(snapshot, tuple) else ()
        if (
            not isinstance(kwargs, dict)
            or len(parts) != len(SNAPSHOT)
            or any(
                not isinstance(a, np.ndarray) or a.dtype != t
                for a, (_, t) in zip(parts, SNAPSHOT, strict=True)
            )
            or bodies.shape != (d.get("num_envs"), 4)
        ):
            raise InvalidStateError(
                "invalid pickled vector env: expected its settings and the arrays that "
                "pickling writes, " + ", ".join(f"{name} ({np.dtype(t)})" for name, t in SNAPSHOT)
            )
        kwargs = dict(kwargs, stiffness=bodies[:, :2], damping=bodies[:, 2:])
        try:
            restored = CoreBatch(len(bodies), **kwargs)
        except TypeError as e:
            raise InvalidStateError(f"invalid pickled vector env settings: {e}") from None
        restored.restore(*snapshot)
        self.__dict__.update(d)
        self._core = restored
        self._token = [True]
        # A shallow copy must not write into the original's arrays either.
        for name in ("_obs", "_rew", "_term", "_trunc", "_ended", "_frame_times"):
            setattr(self, name, getattr(self, name).copy())
        self._info_buffers = tuple(b.copy() for b in self._info_buffers)
        self._frames = None if self._frames is None else list(self._frames)

    @_alone
    def render(self) -> tuple[np.ndarray, ...] | None:
        """One RGB image per sub-env (``render_mode="rgb_array"``), each drawn as
        :meth:`TwoLinkVEEnv.render` draws (``render_fps`` included)."""
        if self.render_mode is None:
            return None
        size, n = self._render_size, self.num_envs
        if self._frame_period is None:
            return tuple(self._core.render(i, *size) for i in range(n))
        if self._frames is None:
            self._frames = [None] * n
        for i, t in enumerate(self._core.times()):
            if self._frames[i] is None or frame_due(t, self._frame_times[i], self._frame_period):
                self._frames[i] = frame = self._core.render(i, *size)
                frame.flags.writeable = False
                self._frame_times[i] = t
        return tuple(self._frames)

    def states(self) -> np.ndarray:
        """The raw states, shape ``(num_envs, 4)`` float64 [q1, q2, q̇1, q̇2] (a copy)."""
        return self._core.states()

    def times(self) -> np.ndarray:
        """Simulated time of each sub-env since its last reset (s)."""
        return self._core.times()

    def bodies(self) -> np.ndarray:
        """Per sub-env k1, k2 (N·m/rad), c1, c2 (N·m·s/rad), shape ``(num_envs, 4)``."""
        return self._core.bodies()

    @_alone
    def reset_to(self, index: int, state: Sequence[float] | np.ndarray) -> None:
        """Starts sub-env ``index`` afresh from ``state`` = [q1, q2, q̇1, q̇2] (rad, rad/s) at
        once, at step 0; a pending next-step autoreset of that sub-env is dropped. For
        wrappers that reset a finished sub-env in the same step (SB3's convention)."""
        self._core.reset_to(index, state)

    @_alone
    def set_body(
        self, index: int, stiffness: tuple[float, float], damping: tuple[float, float]
    ) -> None:
        """Gives sub-env ``index`` new springs and dampers, keeping its state. With
        continuous observations the body must keep them inside the observation space that
        was fixed when the env was made: its bounds grow with the gains, so make the env with
        the largest gains it is to hold."""
        before = self._core.bodies() if self.obs_mode == "continuous" else None
        self._core.set_body(index, stiffness, damping)
        if before is not None:
            space = self.single_observation_space
            new = make_spaces(self._core, "continuous")[0]
            if (new.low < space.low).any() or (new.high > space.high).any():
                old = before[int(index)]
                self._core.set_body(index, (old[0], old[1]), (old[2], old[3]))
                raise InvalidParameterError(
                    f"invalid body stiffness={tuple(stiffness)}, damping={tuple(damping)} for "
                    f"sub-env {index}: its observations could leave the observation space "
                    f"(high {space.high.tolist()}); make the env with the stiffest, most "
                    "damped body it is to hold (stiffness=(0.9, 0.9), damping=(0.9, 0.9) "
                    "covers every genome's)"
                )
