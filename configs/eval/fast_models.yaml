# The price in accuracy of the sensor-rate models: the same combinations with the shipped fast
# models (configs/models/sr-signal-x2-fast.yaml, configs/models/sr-range-x2-fast.yaml) and with
# the full reference models, on BALM's held-out scans 60-69, simulated hall and corridor. ORB,
# one KISS-ICP thread. Nothing to train; the simulated sequences first (git-ignored outputs/):
#   lidarenh simulate --scene hall --scans 20 --out outputs/sim/hall20
#   lidarenh simulate --scene corridor --scans 20 --out outputs/sim/corridor20
#   python eval/odometry.py --config configs/eval/fast_models.yaml
# ORB on 2 pyramid levels (about 40 % of its 8-level time on the 2x signal image):
#   python eval/odometry.py --config configs/eval/fast_models.yaml --sampling.pyramid_levels 2 \
#       --out results/odometry/fast_models_l2
# The city bag has no signal channel: only rng_rng2r runs there (its scan 0 trained the range
# models; scans 1 and 2 did not).
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm, first_scan: 60}
  - {path: outputs/sim/hall20, name: hall}
  - {path: outputs/sim/corridor20, name: corridor}
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city}
out: results/odometry/fast_models
combos: [rng_sig, comb_0, rng_rng2r]   # built-in ones by name (lidarenh/sampling/combos.py)
baselines: [raw, voxel]
prior_work: []
models:
  - {name: fast_gate, sr: [checkpoints/reference/sr-signal-x2-fast, checkpoints/reference/sr-range-x2-fast]}
  - {name: full, sr: [checkpoints/reference/sr-signal-x2.ckpt, checkpoints/reference/sr-range-x2.ckpt]}
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 1
