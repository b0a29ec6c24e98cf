"""TwoLinkVE: Gymnasium environments of the two-link arm with evolvable joint springs and
dampers of Yoshioka & Ito, on a Rust core.

``import twolink_ve`` registers ``TwoLinkVE-v0``::

    import gymnasium as gym
    import twolink_ve

    env = gym.make("TwoLinkVE-v0")                      # the paper's comparison task
    env = gym.make("TwoLinkVE-v0", genome="0007845")    # the evolved body of Table 7
    envs = gym.make_vec("TwoLinkVE-v0", num_envs=4096, vectorization_mode="vector_entry_point")

The native trainers are here too (:func:`learn`, :func:`evaluate_genome`, :class:`Evolution`,
:class:`RunDir`): see :mod:`twolink_ve.trainers`.

Every error raised by the package derives from :class:`TwoLinkError`; bad arguments,
actions, states and genomes also derive from ``ValueError``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from twolink_ve._core import (
    BIN_EDGES,
    TORQUE_LIMIT,
    InternalError,
    InvalidActionError,
    InvalidGenomeError,
    InvalidParameterError,
    InvalidStateError,
    TwoLinkError,
    __version__,
)
from twolink_ve.env import Outcome, TwoLinkVEEnv
from twolink_ve.trainers import (
    Evolution,
    Genome,
    RunDir,
    evaluate_genome,
    learn,
    phenotype,
)
from twolink_ve.vector import TwoLinkVEVectorEnv

__all__ = [
    "BIN_EDGES",
    "ENV_ID",
    "TORQUE_LIMIT",
    "Evolution",
    "Genome",
    "InternalError",
    "InvalidActionError",
    "InvalidGenomeError",
    "InvalidParameterError",
    "InvalidStateError",
    "Outcome",
    "RunDir",
    "TwoLinkError",
    "TwoLinkVEEnv",
    "TwoLinkVEVectorEnv",
    "__version__",
    "evaluate_genome",
    "learn",
    "phenotype",
]

ENV_ID = "TwoLinkVE-v0"
"""The registered id, without ``max_episode_steps`` (see ``TwoLinkVEEnv``'s Episode End)."""

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="twolink_ve.env:TwoLinkVEEnv",
        vector_entry_point="twolink_ve.vector:TwoLinkVEVectorEnv",
    )
