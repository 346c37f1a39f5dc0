# SAC on DrillString-v0: the update-to-data ratio and the network, three seeds each.
#   python -m agents.sweep --config sweeps/sac.yml        (local Ray; --address joins a cluster)
# With 8 envs a gradient step per env step is gradient_steps: 8 (update-to-data ratio 1).
algo: sac
env: drill_env/DrillString-v0
config: ../configs/sac.yml
timesteps: 200000
seeds: [0, 1, 2]
search: grid
space:
  gradient_steps: [4, 8]
  policy_kwargs: ["dict(net_arch=[64, 64])", "dict(net_arch=[256, 256])"]
evaluation: {episodes: 20, tier: window}
cpus_per_trial: 1
