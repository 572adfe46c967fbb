# Choosing the sensor-rate range model of rng_rng2r (issue 15) on validation data only: two
# BALM stretches before the test scans 60-69, and hall and corridor simulated with seed 1 (the
# test sequences of configs/eval/fast_models.yaml use seed 0). ORB on 2 levels, as the
# realtime runs. Inputs (git-ignored):
#   lidarenh simulate --scene hall --scans 20 --seed 1 --out outputs/sim/hall20_seed1
#   lidarenh simulate --scene corridor --scans 20 --seed 1 --out outputs/sim/corridor20_seed1
# and the range models exported as in fast_models.yaml's header (range_nano1) and from
#   configs/sr/fast_nano_x2_range.yaml with --model.net.init_args.skip nearest (range_nano1_nearest)
#   configs/sr/fast_nano_x2_range_distilled.yaml (range_nano1_distilled_w0.5)
# and the gated models (FastSR combine gate): configs/sr/fast_gate_x2_range.yaml on its own
# stack without the distilled config and its logger version fast_gate1_x2_range (gate1), the
# same with --model.net.init_args.blocks 2 and version fast_gate2_x2_range (gate2), and the
# stack its header gives (gate1_distilled_w0.5, shipped as checkpoints/reference/sr-range-x2-fast),
# the others exported to outputs/fast/range_<name>
#   python eval/odometry.py --config configs/eval/fast_range_validation.yaml
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm30, first_scan: 30, max_scans: 10}
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm40, first_scan: 40, max_scans: 10}
  - {path: outputs/sim/hall20_seed1, name: hall_seed1}
  - {path: outputs/sim/corridor20_seed1, name: corridor_seed1}
out: results/odometry/fast_range_validation
combos: [rng_rng2r]
baselines: [raw]
prior_work: []
models:
  - {name: fast, sr: [outputs/fast/range_nano1]}
  - {name: nearest_skip, sr: [outputs/fast/range_nano1_nearest]}
  - {name: distilled_w0.5, sr: [outputs/fast/range_nano1_distilled_w0.5]}
  - {name: gate1, sr: [outputs/fast/range_gate1]}
  - {name: gate2, sr: [outputs/fast/range_gate2]}
  - {name: gate1_distilled_w0.5, sr: [checkpoints/reference/sr-range-x2-fast]}
  - {name: full, sr: [checkpoints/reference/sr-range-x2.ckpt]}
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
  pyramid_levels: 2
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 1
