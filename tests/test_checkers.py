"""Gymnasium's and Stable-Baselines3's env checkers pass for every observation and action
mode."""

from __future__ import annotations

import warnings

import gymnasium as gym
import pytest
from conftest import ACTION_MODES, OBS_MODES
from gymnasium.utils.env_checker import check_env

import twolink_ve


@pytest.mark.parametrize("obs_mode", OBS_MODES)
@pytest.mark.parametrize("actions", ACTION_MODES)
def test_gymnasium_check_env(obs_mode: str, actions: str) -> None:
    env = twolink_ve.TwoLinkVEEnv(obs_mode=obs_mode, actions=actions, start_noise=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("observe", ["all", "angles", "rates", "none"])
def test_gymnasium_check_env_observed_subsets(observe: str) -> None:
    for obs_mode in OBS_MODES:
        check_env(
            twolink_ve.TwoLinkVEEnv(observe=observe, obs_mode=obs_mode), skip_render_check=True
        )


def test_gymnasium_check_env_renders() -> None:
    check_env(gym.make("TwoLinkVE-v0", render_mode="rgb_array").unwrapped)


@pytest.mark.parametrize("obs_mode", OBS_MODES)
@pytest.mark.parametrize("actions", ACTION_MODES)
def test_sb3_check_env(obs_mode: str, actions: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = twolink_ve.TwoLinkVEEnv(obs_mode=obs_mode, actions=actions)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # SB3 recommends a [-1, 1] action Box; the torques are ±0.5 N·m by design.
        warnings.filterwarnings("ignore", message=".*symmetric and normalized Box action.*")
        sb3_check_env(env, warn=True)


def test_sb3_trains_a_few_steps() -> None:
    from stable_baselines3 import PPO

    env = gym.make("TwoLinkVE-v0", obs_mode="continuous")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=128)
