env_id: TwoLinkVE-v0
algo: a2c
seed: 1
timesteps: 400000
n_envs: 16
body: bare
env_kwargs:
  obs_mode: continuous
  stiffness:
  - 0.0
  - 0.0
  damping:
  - 0.0
  - 0.0
hyperparams:
  n_envs: 16
  n_timesteps: 1000000
  policy: MlpPolicy
  n_steps: 32
  gamma: 0.999
  gae_lambda: 0.95
  ent_coef: 0.01
  learning_rate: 0.0007
  policy_kwargs:
    net_arch:
    - 64
    - 64
  env_kwargs:
    obs_mode: continuous
train_config:
  algo: a2c
  timesteps: 400000
  seed: 1
  out: benchmarks/results/baselines/compare/runs/bare
  env_kwargs:
    stiffness:
    - 0.0
    - 0.0
    damping:
    - 0.0
    - 0.0
  body: bare
  hyperparams: null
  n_envs: null
  eval_freq: 80000
  eval_episodes: 1
  tensorboard: false
  save_model: true
  torch_threads: 1
  vec_env: native
  run_name: TwoLinkVE-v0__a2c__1__1797184003
command: .venv/bin/python -m twolink_ve.baselines compare --budget 400000 --seeds
  3 --out benchmarks/results/baselines/compare --evolve-run benchmarks/results/baselines/evolve-run
success_window: 10
versions:
  twolink-ve: 0.1.0
  stable-baselines3: 2.9.2
  torch: 2.15.0
  gymnasium: 1.4.0
  numpy: 2.4.6
  python: 3.11.7
git_commit: b986eff05b5a9d77b2bbd71b8a56b275f65cfec5
machine:
  cpu: Intel(R) Xeon(R) Processor
  cores: 2
  platform: Linux-6.18.44-fc-v1607-x86_64-with-glibc2.36
  torch_threads: 1
