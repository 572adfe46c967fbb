# The paper's whole downstream run in one command:
#   python eval/odometry.py --config configs/eval/paper.yaml
# Simulated sequences first (git-ignored outputs/):
#   lidarenh simulate --scene hall --scans 120 --out outputs/sim/hall
#   lidarenh simulate --scene corridor --scans 120 --out outputs/sim/corridor
# Add SR / colorization checkpoints under `models` (each entry is one row group of the tables):
#   models: [{name: carn_range, sr: [checkpoints/sr/range/best.ckpt], colorizer: null}]
recordings:
  - {path: outputs/sim/hall, name: hall}
  - {path: outputs/sim/corridor, name: corridor}
  # 3 scans, its mocap poses; the low-bandwidth profile has no signal: reflectivity stands in
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city, signal_channel: reflectivity}
  - {path: ../shared/data/spinning/hilti, name: hilti}                 # range only
  - {path: ../shared/data/spinning/nuscenes, name: nuscenes}           # range only, 2 Hz
out: results/odometry/paper
# combos: the paper's comb_0..comb_6 + rng_sig, rng_only, rng_rng2r (lidarenh/sampling/combos.py)
baselines: [raw, voxel]
prior_work: ["4_7", "5_5", "7_5"]   # quoted: YAML reads 4_7 as the number 47
sampling:
  detector: orb          # orb | sift | gftt | fast | dog | harris | aliked (+ weights)
  max_keypoints: 500     # per image plane
  weights: null          # ../shared/weights/aliked-n16.pth for aliked
  signal_channel: signal
odometry:
  max_range: 100.0
  min_range: 0.0
  voxel_size: null       # max_range / 100, as KISS-ICP
  deskew: true
  threads: 1             # KISS-ICP threads per recording: 1 = bit-reproducible tables
workers: 2
