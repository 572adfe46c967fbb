# The real downstream run with a signal channel:
#   python eval/odometry.py --config configs/eval/real.yaml
# BALM (../shared/data/real/balm-os0-64-70scans): a real 64-beam, 2048-column sensor with signal,
# 2 Hz keyframes and their bundle-adjusted poses, all 70 scans (the longest real sequence with
# signal here); the city bag (3 scans, mocap poses, too short to rank anything: the tables say
# so; its low-bandwidth profile has no signal, so reflectivity is the signal image). Native
# images (rng_sig), the paper's comb_0..comb_6 with the shipped reference models, raw and voxel
# KISS-ICP, the paper's prior work 4_7, 5_5, 7_5, and every keypoint row's equal-budget voxel,
# random and FPS partners; ORB keypoints (500 per image plane). Nothing to train first.
# Scans the models saw: the reference signal SR model trained on BALM 0-51 (52-57 chose its
# settings, 60-69 are its test scans); the colorizer never saw BALM nor the city bag; the range
# model trained on the city bag's scan 0. For rows on scans no model trained on, score BALM
# 52-69 alone: --recordings '[{path: ../shared/data/real/balm-os0-64-70scans, first_scan: 52}]'
# (configs/eval/verdict.yaml holds both). Results: docs/reports/ (the downstream judge report).
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm-0-69}
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city, signal_channel: reflectivity}
out: results/odometry/real
combos: [rng_sig, rng_rng2r, comb_0, comb_1, comb_2, comb_3, comb_4, comb_5, comb_6]
baselines: [raw, voxel]
equal_budget: [voxel, random, fps]
budgets: [100, 200, 400, 800, 1600, 3200, 6400]
prior_work: ["4_7", "5_5", "7_5"]   # quoted: YAML reads 4_7 as the number 47
models:
  - {name: native}
  - name: reference     # lidar-trained: edge-keeping range SR, signal SR, colorizer
    sr: [checkpoints/reference/sr-range-x2.ckpt, checkpoints/reference/sr-signal-x2]
    colorizer: checkpoints/reference/colorize.ckpt
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 2
