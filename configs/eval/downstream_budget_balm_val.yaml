# Calibration for configs/eval/downstream_budget_balm.yaml, on BALM's validation scans 52-57
# only (never its test scans): how many ORB keypoints per image give the keypoint sets about as
# many points per frame as KISS-ICP's voxel sample keeps, so the test run can judge them at
# voxel's budget. Only the point counts are read from this run, not the errors.
#   python eval/odometry.py --config configs/eval/downstream_budget_balm_val.yaml
# Measured: voxel 1289 points per frame; comb_0 keeps 608-617 points at 1000 keypoints,
# 1120-1125 at 2000 and 1932-1950 at 4000, so 2500 keypoints is voxel's budget (~1300 by
# linear interpolation). docs/reports/2026-12-25-downstream-budget-balm.md.
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm-52-57, first_scan: 52, max_scans: 6}
out: results/odometry/downstream_budget_balm_val
combos: [comb_0]
baselines: [voxel]
prior_work: []
equal_budget: []
bootstrap: {block: 3, draws: 200, seed: 0, level: 0.95, min_frames: 4}
models:
  - {name: native}
  - {name: lidar-carn, sr: [checkpoints/reference/sr-signal-x2]}
  - {name: objective, sr: [checkpoints/reference/sr-signal-x2-fast-downstream.ckpt]}
detectors:
  - {label: orb-1000, max_keypoints: 1000}
  - {label: orb-2000, max_keypoints: 2000}
  - {label: orb-4000, max_keypoints: 4000}
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry: {max_range: 100.0, deskew: true, threads: 1}
workers: 1
