# Your own recording: a bag, pcap/osf, cloud folder or KITTI sequence with ground truth
# (its own pose topic, or a TUM / KITTI / TIERS csv side file), scored with the shipped models.
#   export RECORDING=/data/my_drive.bag GROUND_TRUTH=/data/my_drive_poses.tum
#   python eval/odometry.py --config configs/eval/own_recording.yaml
# Without a side file, drop ground_truth (the recording's own pose topic is used when it has
# one). Score your own checkpoints by adding a model set:
#   --models+='{name: mine, sr: [checkpoints/sr/my_run/checkpoints/last.ckpt]}'
# Long recordings: first_scan / max_scans / stride below, or shard the run (docs/evaluation.md).
recordings:
  - path: ${RECORDING}
    name: mine
    ground_truth: ${GROUND_TRUTH}
    first_scan: 0
    max_scans: null
    stride: 1
out: results/odometry/own
combos: [rng_sig, comb_0, rng_rng2r, rng_sig_sr]
baselines: [raw, voxel]
prior_work: ["4_7"]
equal_budget: [voxel, random, fps]
budgets: [200, 400, 800, 1600, 3200]
bootstrap: {block: 10, draws: 1000, seed: 0, level: 0.95, min_frames: 10}
models:
  - {name: native}
  - name: lidar-trained
    sr: [checkpoints/reference/sr-range-x2.ckpt, checkpoints/reference/sr-signal-x2]
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 1
