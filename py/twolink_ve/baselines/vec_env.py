"""An SB3 ``VecEnv`` over the native vector env: every sub-env stepped in Rust in one call.

Stable-Baselines3 does not accept Gymnasium's ``VectorEnv``; it wants its own ``VecEnv``
with *same-step* autoreset (a finished sub-env is reset inside the step that ended it, its
last observation handed over in ``infos[i]["terminal_observation"]``). The native batch
resets on the *next* step instead, so :class:`NativeVecEnv` resets finished sub-envs itself:

* the start state of each new episode is drawn by one single :class:`TwoLinkVEEnv` per
  sub-env, seeded exactly as SB3's ``DummyVecEnv`` seeds its envs (``seed + i``); so the
  start states, with or without ``start_noise``, equal those of ``DummyVecEnv``;
* the batch's sub-env is then restarted from that state (its pending autoreset cancelled),
  and the start observation (computed natively by that single env) is returned.

Nothing of the physics or the task is computed here. The result matches ``DummyVecEnv``
over ``gym.make("TwoLinkVE-v0", ...)`` step for step, ``infos`` and ``reset_infos``
included (tests/test_baselines_vec_env.py). Pickling, ``copy.copy`` and ``copy.deepcopy``
make an independent VecEnv that continues exactly as the original would.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

try:
    from stable_baselines3.common.vec_env.base_vec_env import (
        VecEnv,
        VecEnvIndices,
        VecEnvObs,
        VecEnvStepReturn,
        tile_images,
    )
except ModuleNotFoundError as e:  # the extra is not installed: say how to install it
    from twolink_ve.baselines import missing_extra

    if (hint := missing_extra(e, __name__)) is None:
        raise
    raise ModuleNotFoundError(hint, name=(e.name or "").partition(".")[0]) from e

from twolink_ve import ENV_ID, TwoLinkVEEnv, TwoLinkVEVectorEnv
from twolink_ve._core import InvalidParameterError

__all__ = ["NativeVecEnv", "check_env_kwargs", "make_dummy_vec_env"]


def check_env_kwargs(env_kwargs: Any, exclude: tuple[str, ...] = ()) -> dict[str, Any]:
    """``env_kwargs`` (None: none) as a dict of keyword arguments of ``TwoLinkVE-v0``, those
    of :class:`TwoLinkVEEnv` but ``exclude``; another key (a misspelt one, or one of the
    vector env's, such as ``threads``) is refused with the keys it takes named. The
    episode's length is ``max_time``; ``max_episode_steps`` is not one of them."""
    if env_kwargs is None:
        return {}
    if not isinstance(env_kwargs, Mapping):
        raise InvalidParameterError(
            f"invalid env_kwargs {env_kwargs!r}: expected a dict of keyword arguments of {ENV_ID}"
        )
    taken = set(inspect.signature(TwoLinkVEEnv.__init__).parameters) - {"self", *exclude}
    unknown = sorted(set(env_kwargs) - taken)
    if unknown:
        hint = (
            " (the episode's length is max_time, in s)" if "max_episode_steps" in unknown else ""
        )
        raise InvalidParameterError(
            f"unknown env kwargs {unknown} for {ENV_ID}: expected some of "
            f"{', '.join(sorted(taken))}{hint}"
        )
    return dict(env_kwargs)


class NativeVecEnv(VecEnv):
    """``n_envs`` sub-envs of ``TwoLinkVE-v0`` with the keyword arguments ``env_kwargs``
    (those of :class:`twolink_ve.TwoLinkVEEnv`), as one SB3 ``VecEnv``; ``threads`` (default
    1) and ``max_episode_steps`` as :class:`twolink_ve.TwoLinkVEVectorEnv` takes them."""

    def __init__(
        self,
        n_envs: int = 1,
        env_kwargs: dict[str, Any] | None = None,
        *,
        threads: int = 1,
        max_episode_steps: int | None = None,
    ) -> None:
        kwargs = check_env_kwargs(env_kwargs)
        # The vector env refuses a render mode other than None and "rgb_array".
        self._vec = TwoLinkVEVectorEnv(
            num_envs=n_envs,
            copy=False,
            threads=threads,
            max_episode_steps=max_episode_steps,
            **kwargs,
        )
        # The start-state envs never render: no per-frame option reaches them.
        single = {k: v for k, v in kwargs.items() if k not in ("render_mode", "render_fps")}
        # One single env per sub-env, only to draw start states (and their observations)
        # with the same seeds and the same native noise generator as DummyVecEnv would.
        self._starters = [TwoLinkVEEnv(**single) for _ in range(n_envs)]
        # The spec each env of `gym.make(ENV_ID, **env_kwargs)` carries.
        self._spec = dataclasses.replace(
            gym.spec(ENV_ID), kwargs=dict(kwargs), max_episode_steps=max_episode_steps
        )
        self.env_kwargs = kwargs
        self._actions: np.ndarray | None = None
        super().__init__(n_envs, self._vec.single_observation_space, self._vec.single_action_space)
        # Only what the constructor accepts (SB3's default adds "human"), and the env's rate:
        # one frame per step plays in real time.
        self.metadata = {
            "render_modes": ["rgb_array"],
            "render_fps": self._vec.metadata["render_fps"],
        }
        self._tiled: tuple[tuple[int, ...], np.ndarray] | None = None

    # -- SB3 VecEnv API -------------------------------------------------------------------

    def reset(self) -> VecEnvObs:
        for i, env in enumerate(self._starters):
            options = self._options[i] or None
            _, self.reset_infos[i] = env.reset(seed=self._seeds[i], options=options)
        states = np.array([info["state"] for info in self.reset_infos], dtype=np.float64)
        obs, _ = self._vec.reset(options={"init_state": states})
        self._reset_seeds()
        self._reset_options()
        return obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        assert self._actions is not None, "step_async must be called before step_wait"
        obs, rew, term, trunc, vinfo = self._vec.step(self._actions)
        self._actions = None
        obs = obs.copy()
        dones = term | trunc
        infos = self._step_infos(vinfo)
        for i in np.flatnonzero(dones):
            infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            infos[i]["terminal_observation"] = obs[i].copy()
            start, self.reset_infos[i] = self._starters[i].reset()
            self._vec.reset_to(int(i), self.reset_infos[i]["state"])
            obs[i] = start
        return obs, rew.astype(np.float32), dones, infos

    def _step_infos(self, vinfo: dict[str, Any]) -> list[dict[str, Any]]:
        """One dict per sub-env, as ``DummyVecEnv`` over the single env makes them."""
        if not vinfo:
            return [{"TimeLimit.truncated": False} for _ in range(self.num_envs)]
        states = vinfo["state"].copy()
        times = vinfo["time"].tolist()
        outcomes = vinfo["outcome"].tolist()
        return [
            {"state": s, "time": t, "outcome": o, "TimeLimit.truncated": False}
            for s, t, o in zip(states, times, outcomes, strict=True)
        ]

    def __copy__(self) -> NativeVecEnv:
        # A shallow copy must not share the native batch (stepping it would move this one).
        twin = object.__new__(type(self))
        twin.__dict__.update(self.__dict__)
        twin._vec = copy.copy(self._vec)
        twin._starters = [copy.copy(e) for e in self._starters]
        for name in ("_seeds", "_options", "reset_infos"):
            setattr(twin, name, list(getattr(self, name)))
        return twin

    def render(self, mode: str | None = None) -> np.ndarray | None:
        """SB3's tiled image of the sub-envs; while no sub-env drew a new frame (the
        ``render_fps`` option), the same array again, so that a recorder holding one frame per
        step holds one image per drawn frame."""
        if mode not in (None, "rgb_array") or self.render_mode != "rgb_array":
            return super().render(mode)
        images = self._vec.render()
        if images is None:
            return None
        key = tuple(id(f) for f in images)
        fps_set = self.env_kwargs.get("render_fps") is not None
        if fps_set and self._tiled is not None and self._tiled[0] == key:
            return self._tiled[1]
        tiled = tile_images(list(images))
        tiled.flags.writeable = not fps_set
        self._tiled = (key, tiled)
        return tiled

    def close(self) -> None:
        self._vec.close()
        for env in self._starters:
            env.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        images = self._vec.render()
        return list(images) if images is not None else [None] * self.num_envs

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """What ``DummyVecEnv`` over ``gym.make`` gives: each sub-env's live ``state``, the
        ``render_mode``, the ``spec`` and ``_max_episode_steps`` of ``gym.make``, and
        everything else (spaces, generators, body, ``dt``, ``metadata``, …) of the single env
        that draws the sub-env's start states, which holds the same settings."""
        idx = list(self._get_indices(indices))
        if attr_name == "state":
            states = self._vec.states()
            return [states[i] for i in idx]
        own = {"render_mode": self._vec.render_mode, "spec": self._spec}
        # `_max_episode_steps` is a TimeLimit's: only with a limit, as gym.make adds one.
        if self._spec.max_episode_steps is not None:
            own["_max_episode_steps"] = self._spec.max_episode_steps
        if attr_name in own:
            return [own[attr_name] for _ in idx]
        return [getattr(self._starters[i], attr_name) for i in idx]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise NotImplementedError(
            "NativeVecEnv sub-envs share one native batch; build a new NativeVecEnv instead "
            f"of setting {attr_name!r}"
        )

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        raise NotImplementedError(
            f"NativeVecEnv cannot call {method_name!r} on single sub-envs: they are stepped "
            "together natively"
        )

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    # -- extras ---------------------------------------------------------------------------

    def states(self) -> np.ndarray:
        """Raw states of the sub-envs, ``(n_envs, 4)`` [q1, q2, q̇1, q̇2] (rad, rad/s)."""
        return self._vec.states()


def make_dummy_vec_env(n_envs: int = 1, env_kwargs: dict[str, Any] | None = None) -> VecEnv:
    """SB3's ``DummyVecEnv`` over ``gym.make("TwoLinkVE-v0", **env_kwargs)``: the reference
    :class:`NativeVecEnv` is checked against and compared with."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    kwargs = dict(env_kwargs or {})
    return DummyVecEnv([lambda: gym.make(ENV_ID, **kwargs) for _ in range(n_envs)])
