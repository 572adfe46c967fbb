# The downstream-aware and plain lidar-trained models at voxel KISS-ICP's point budget on BALM's
# test scans 58-69 (never read in training or in choosing). The keypoint count that gives the
# keypoint sets voxel's budget, 2500 ORB keypoints per image, was fixed on validation scans
# 52-57 by point counts alone (configs/eval/downstream_budget_balm_val.yaml); 500, 1000 and
# 4000 draw each keypoint set's error-against-points curve beside the subsamplers' sweep.
#   python eval/odometry.py --config configs/eval/downstream_budget_balm.yaml
# The models are those of configs/eval/downstream_objective_balm.yaml (its header says how to
# train the checkpoints/sr/dsw_* seeds). The study: docs/reports/2026-12-25-downstream-budget-balm.md.
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm-58-69, first_scan: 58}
out: results/odometry/downstream_budget_balm
combos: [rng_sig, comb_0]
baselines: [raw, voxel]
prior_work: []
equal_budget: [voxel, random, fps]
budgets: [200, 400, 800, 1600, 3200, 6400]
bootstrap: {block: 6, draws: 1000, seed: 0, level: 0.95, min_frames: 10}
models:
  - {name: native}
  - {name: camera-carn-m, sr: [checkpoints/reference/camera-carn-m-x2]}
  - {name: lidar-carn, sr: [checkpoints/reference/sr-signal-x2]}
  - {name: lidar-fast, sr: [checkpoints/reference/sr-signal-x2-fast.ckpt]}
  - {name: plain, sr: [checkpoints/sr/dsw_0_0/checkpoints/last.ckpt]}
  - {name: objective, sr: [checkpoints/reference/sr-signal-x2-fast-downstream.ckpt]}
  - {name: plain-s1, sr: [checkpoints/sr/dsw_0_0_s1/checkpoints/last.ckpt]}
  - {name: plain-s2, sr: [checkpoints/sr/dsw_0_0_s2/checkpoints/last.ckpt]}
  - {name: objective-s1, sr: [checkpoints/sr/dsw_0.3_0_s1/checkpoints/last.ckpt]}
  - {name: objective-s2, sr: [checkpoints/sr/dsw_0.3_0_s2/checkpoints/last.ckpt]}
detectors:
  - {label: orb-500, max_keypoints: 500}
  - {label: orb-1000, max_keypoints: 1000}
  - {label: orb-2500, max_keypoints: 2500}
  - {label: orb-4000, max_keypoints: 4000}
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 2
