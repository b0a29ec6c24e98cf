env_id: TwoLinkVE-v0
algo: ppo
seed: 0
timesteps: 4000000
n_envs: 16
body: bare
env_kwargs:
  obs_mode: continuous
hyperparams:
  n_envs: 16
  n_timesteps: 1000000
  policy: MlpPolicy
  n_steps: 512
  batch_size: 512
  n_epochs: 4
  gamma: 0.999
  gae_lambda: 0.98
  ent_coef: 0.01
  learning_rate: 0.0003
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 64
    - 64
  env_kwargs:
    obs_mode: continuous
train_config:
  algo: ppo
  timesteps: 4000000
  seed: 0
  out: benchmarks/results/baselines/long
  env_kwargs: {}
  body: bare
  hyperparams: null
  n_envs: null
  eval_freq: 500000
  eval_episodes: 1
  tensorboard: false
  save_model: true
  torch_threads: 1
  vec_env: native
  run_name: null
command: .venv/bin/python -m twolink_ve.baselines train --algo ppo --timesteps 4000000
  --seed 0 --body bare --out benchmarks/results/baselines/long --eval-freq 500000
success_window: 10
versions:
  twolink-ve: 0.1.0
  stable-baselines3: 2.9.2
  torch: 2.15.0
  gymnasium: 1.4.0
  numpy: 2.4.6
  python: 3.11.7
git_commit: 90986e0079c24afeb0e9d4888b18438a068ad038
machine:
  cpu: Intel(R) Xeon(R) Processor
  cores: 2
  platform: Linux-6.18.44-fc-v1607-x86_64-with-glibc2.36
  torch_threads: 1
