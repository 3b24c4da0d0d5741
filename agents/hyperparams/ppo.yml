# RL Baselines3 Zoo hyperparameters for AStarLab (python -m rl_zoo3.train --algo ppo --env AStarLab-v0
# --gym-packages astarlab --conf-file <this file>, or python -m astarlab.zoo train --algo ppo).
# Zoo looks hyperparameters up by the --env id, which must be the registered short id "AStarLab-v0".
# The observation is a Dict (lidar, goal, velocity): MultiInputPolicy. VecNormalize normalises every key
# (Zoo saves the statistics as <run>/AStarLab-v0/vecnormalize.pkl, which astarlab's ppo agent finds).
# Environment keys go on the command line: --env-kwargs scenario:"'lab'" num_humans:5
AStarLab-v0:
  n_timesteps: !!float 1e6
  policy: 'MultiInputPolicy'
  n_envs: 2
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]))"
