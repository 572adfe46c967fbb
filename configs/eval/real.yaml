# The first real downstream run with a signal channel (issue 11):
#   python eval/odometry.py --config configs/eval/real.yaml
# BALM (../shared/data/real/balm-os0-64-70scans): a real 64-beam, 2048-column sensor with signal,
# 2 Hz keyframes and their bundle-adjusted poses; the city bag (3 scans, mocap poses;
# its low-bandwidth profile has no signal, so reflectivity is the signal image). Native images
# (rng_sig), the paper's comb_0..comb_6 with the shipped reference models, raw and voxel
# KISS-ICP and the paper's prior work 4_7, 5_5, 7_5; ORB keypoints (500 per image plane).
# Nothing to train first: the models are the reference checkpoints in checkpoints/reference/.
# Measured on 2 CPU cores: 118 s with nothing else running, 319 s at load ~6-7, 1091 s at
# load ~18;
# tables in README "Real data: BALM and city" (re-run at e199d41 with the ring search's BALM rows
# and the present reference colorizer, spec version 4; 90 s on 2 idle cores).
# BALM scans 52-69 (9 s, 7 m): the reference signal SR model trained on BALM 0-51 and never
# saw these; the colorizer never saw BALM (nor the city bag). The whole 70-scan sequence
# without models (native, raw, voxel, prior work; 47 s on a quiet machine):
#   python eval/odometry.py --config configs/eval/real.yaml --models '[{name: native}]' \
#       --recordings '[{path: ../shared/data/real/balm-os0-64-70scans, name: balm}]' \
#       --out results/odometry/real_balm70_native
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm-52-69, first_scan: 52}
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city, signal_channel: reflectivity}
out: results/odometry/real
combos: [rng_sig, rng_rng2r, comb_0, comb_1, comb_2, comb_3, comb_4, comb_5, comb_6]
baselines: [raw, voxel]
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
