# KITTI odometry sequences 00-10 (the ones with ground truth), scored by the downstream judge.
#   export KITTI_ROOT=/data/kitti/dataset     # holds sequences/00..21 and poses/00..10.txt
#   python eval/odometry.py --config configs/eval/kitti.yaml
# The reader converts the camera poses to the lidar frame with each sequence's calib.txt and
# takes the remission as the signal image (lidarenh/io/clouds/kitti.py). Segment errors use the
# devkit's 100-800 m lengths (every sequence is long enough), so seg_trans_pct and
# seg_rot_deg_per_m compare with the KITTI leaderboard's translation and rotation errors
# (the devkit reports deg/m x 100 as deg/100 m).
# The lidar-trained signal SR model answers in the photon-count scale it was trained on, not
# in KITTI's remission in [0, 1], so it is not in this config; the range SR model is.
# Runtime: about 60-70 min per 1000 scans per process on a 2-core machine (timed on the KITTI
# raw HDL-64E scans in shared/, docs/reports/2026-12-24-downstream-judge.md); 11 sequences
# hold 23,201 scans (about a day in one process). Spread it over a job array:
#   python eval/odometry.py --config configs/eval/kitti.yaml --shard $K/11 --out results/kitti-$K
#   python eval/odometry.py --merge results/kitti-* --out results/kitti
recordings:
  - {path: "${KITTI_ROOT}", name: kitti-00, options: {sequence: "00"}}
  - {path: "${KITTI_ROOT}", name: kitti-01, options: {sequence: "01"}}
  - {path: "${KITTI_ROOT}", name: kitti-02, options: {sequence: "02"}}
  - {path: "${KITTI_ROOT}", name: kitti-03, options: {sequence: "03"}}
  - {path: "${KITTI_ROOT}", name: kitti-04, options: {sequence: "04"}}
  - {path: "${KITTI_ROOT}", name: kitti-05, options: {sequence: "05"}}
  - {path: "${KITTI_ROOT}", name: kitti-06, options: {sequence: "06"}}
  - {path: "${KITTI_ROOT}", name: kitti-07, options: {sequence: "07"}}
  - {path: "${KITTI_ROOT}", name: kitti-08, options: {sequence: "08"}}
  - {path: "${KITTI_ROOT}", name: kitti-09, options: {sequence: "09"}}
  - {path: "${KITTI_ROOT}", name: kitti-10, options: {sequence: "10"}}
out: results/odometry/kitti
combos: [rng_sig, rng_only, rng_rng2r]
baselines: [raw, voxel]
prior_work: ["4_7"]
equal_budget: [voxel, random, fps]
budgets: [250, 500, 1000, 2000, 4000]
bootstrap: {block: 50, draws: 1000, seed: 0, level: 0.95, min_frames: 10}
models:
  - {name: native}
  - {name: lidar-range, sr: [checkpoints/reference/sr-range-x2.ckpt]}
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: false     # KITTI odometry scans are already motion-compensated and carry no times
  threads: 1
workers: 2
