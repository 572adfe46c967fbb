# The price in accuracy of the sensor-rate models (issue 15): the same combinations with the
# fast FastSR "nano" models and with the full reference models, on BALM's held-out scans 60-69,
# simulated hall and corridor. ORB, one KISS-ICP thread.
#   python eval/odometry.py --config configs/eval/fast_models.yaml
# Inputs first (git-ignored outputs/):
#   lidarenh simulate --scene hall --scans 20 --out outputs/sim/hall20
#   lidarenh simulate --scene corridor --scans 20 --out outputs/sim/corridor20
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml --config configs/sr/fast_nano_x2_signal.yaml \
#       --model.net.init_args.blocks 1 --trainer.logger.init_args.version fast_nano1_x2_signal_e10
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/edge_x2_range_carn.yaml --config configs/sr/fast_nano_x2_range.yaml \
#       --model.net.init_args.blocks 1 --trainer.logger.init_args.version fast_nano1_x2_range
#   lidarenh export checkpoints/sr/fast_nano1_x2_signal_e10/checkpoints/last.ckpt --format onnx \
#       --out outputs/fast/nano1_signal
#   lidarenh export checkpoints/sr/fast_nano1_x2_range/checkpoints/last.ckpt --format onnx \
#       --out outputs/fast/range_nano1
# (range_nano1, one residual unit, is the range model eval/bench_pipeline.py --preset realtime
# timed until the gated model; the two-unit range_nano gave rng_rng2r 1.907 / 0.266 / 0.125 m on
# BALM / hall / corridor). The nano1 signal model and the gated range model of
# configs/sr/fast_gate_x2_range.yaml (chosen on configs/eval/fast_range_validation.yaml) ship
# as checkpoints/reference/sr-signal-x2-fast and sr-range-x2-fast (the ONNX exports of the runs
# above, byte for byte; configs/sr/fast_nano1_x2_signal.yaml is that signal run as a config);
# fast_gate pairs them. The realtime rows of README run it with
#   python eval/odometry.py --config configs/eval/fast_models.yaml --sampling.pyramid_levels 2 \
#       --out results/odometry/fast_models_l2
# The city bag has no signal channel: only rng_rng2r runs there (its scan 0 trained the range
# models; scans 1 and 2 did not).
# README's 2-level rows: the same with --sampling.pyramid_levels 2 --out
# results/odometry/fast_models_l2; its distilled row (the signal model chosen on
# configs/eval/fast_models_validation.yaml) also with
#   --models '[{name: distilled, sr: [outputs/fast/nano1_signal_distilled_w0.5,
#              outputs/fast/range_nano1]}]'
# after training it with configs/sr/fast_nano_x2_signal_distilled.yaml (its header) and
#   lidarenh export checkpoints/sr/fast_nano1_x2_signal_distilled_w0.5/checkpoints/last.ckpt \
#       --format onnx --out outputs/fast/nano1_signal_distilled_w0.5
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
  - {name: fast, sr: [checkpoints/reference/sr-signal-x2-fast, outputs/fast/range_nano1]}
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
