env_id: TwoLinkVE-v0
algo: dqn
seed: 1
timesteps: 400000
n_envs: 16
body: paper-evolved
env_kwargs:
  obs_mode: continuous
  stiffness:
  - 0.4
  - 0.5
  damping:
  - 0.7
  - 0.8
hyperparams:
  n_envs: 16
  n_timesteps: 1000000
  policy: MlpPolicy
  learning_rate: 0.0001
  buffer_size: 200000
  learning_starts: 10000
  batch_size: 128
  gamma: 0.999
  train_freq: 1
  gradient_steps: 1
  target_update_interval: 5000
  exploration_fraction: 0.2
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.01
  policy_kwargs:
    net_arch:
    - 64
    - 64
  env_kwargs:
    obs_mode: continuous
train_config:
  algo: dqn
  timesteps: 400000
  seed: 1
  out: benchmarks/results/baselines/compare/runs/paper-evolved
  env_kwargs:
    stiffness:
    - 0.4
    - 0.5
    damping:
    - 0.7
    - 0.8
  body: paper-evolved
  hyperparams: null
  n_envs: null
  eval_freq: 80000
  eval_episodes: 1
  tensorboard: false
  save_model: true
  torch_threads: 1
  vec_env: native
  run_name: TwoLinkVE-v0__dqn__1__1797184450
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
git_commit: 6d2a26b9f4c3e6bedca77ad0b62afe029b576e5c
machine:
  cpu: Intel(R) Xeon(R) Processor
  cores: 2
  platform: Linux-6.18.44-fc-v1607-x86_64-with-glibc2.36
  torch_threads: 1
