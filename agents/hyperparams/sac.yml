# RL Baselines3 Zoo hyperparameters for AStarLab (python -m rl_zoo3.train --algo sac --env AStarLab-v0
# --gym-packages astarlab --conf-file <this file>, or python -m astarlab.zoo train --algo sac).
# Keyed by the registered short id "AStarLab-v0" (Zoo's lookup key is the --env id). Dict observation:
# MultiInputPolicy; observations normalised (statistics in <run>/AStarLab-v0/vecnormalize.pkl), rewards
# not (an off-policy replay buffer would store rewards scaled by a moving statistic).
AStarLab-v0:
  n_timesteps: !!float 5e5
  policy: 'MultiInputPolicy'
  n_envs: 1
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 10000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  ent_coef: 'auto'
  policy_kwargs: "dict(net_arch=[256, 256])"
