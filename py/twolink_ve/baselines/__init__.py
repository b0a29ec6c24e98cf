"""Stable-Baselines3 baselines on ``TwoLinkVE-v0`` and the comparison study.

``python -m twolink_ve.baselines train|compare|report`` (see ``--help``). Needs the
``baselines`` extra: ``pip install "twolink-ve[baselines]"``.

* :mod:`~twolink_ve.baselines.vec_env` — :class:`NativeVecEnv`, an SB3 ``VecEnv`` over the
  native vector env;
* :mod:`~twolink_ve.baselines.train` — one SB3 run, hyperparameters from
  :mod:`~twolink_ve.baselines.hyperparams` (RL-Zoo-style YAML);
* :mod:`~twolink_ve.baselines.native` — the paper's native Q-learner on an env-step budget;
* :mod:`~twolink_ve.baselines.metrics` — the success measures, defined once for all;
* :mod:`~twolink_ve.baselines.compare` and :mod:`~twolink_ve.baselines.report` — the
  matrix and its report.
"""
