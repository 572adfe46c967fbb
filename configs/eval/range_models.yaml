# Rank range SR checkpoints by what they do for odometry on the real range-only recordings
# (no signal channel there, so only rng / rng_2r keypoints). One model set per checkpoint;
# leaderboard.md ranks them:
#   python eval/odometry.py --config configs/eval/range_models.yaml
recordings:
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city}
  - {path: ../shared/data/spinning/hilti, name: hilti}
  - {path: ../shared/data/spinning/nuscenes, name: nuscenes}
out: results/odometry/range_models
combos: [rng_only, rng_rng2r]   # built-in ones by name (lidarenh/sampling/combos.py)
baselines: [raw, voxel]
prior_work: []
models:
  # trained with city 0/1, hilti and nuscenes (configs/sr/carn_x2_range.yaml)
  - {name: carn_range_all, sr: [checkpoints/downstream/sr_range.ckpt]}
  # never saw these recordings (configs/sr/carn_x2_range_downstream.yaml)
  - {name: carn_range_heldout, sr: [checkpoints/exported/sr_range_downstream]}
workers: 2
