# Choosing the sensor-rate signal model of issue 15 on VALIDATION scans, never on the test scans
# of configs/eval/fast_models.yaml (BALM 60-69, hall, corridor): comb_0 with ORB on 2 scale
# levels (eval/bench_pipeline.py --preset realtime) on two BALM stretches, 30-39 and 40-49, for
# each candidate fast model and the full models. Both SR models trained on BALM 0-51's images,
# so both are equally favoured here; what is compared is the gap between fast and full.
#   python eval/odometry.py --config configs/eval/fast_models_validation.yaml
# Candidates (outputs/, git-ignored): nano1_signal as configs/eval/fast_models.yaml says; the
# same distilled from the reference signal model (configs/sr/fast_nano_x2_signal_distilled.yaml,
# --model.teacher_weight 0.5 or 1.0, exported to outputs/fast/nano1_signal_distilled_w0.5 / _w1.0).
# (A first candidate, nano1 trained 30 epochs instead of 10, came out worse than the 10-epoch
# one on both stretches: 3.531 / 0.678 m against 3.480 / 0.548 m, full 2.607 / 0.500 m.)
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm30, first_scan: 30, max_scans: 10}
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm40, first_scan: 40, max_scans: 10}
out: results/odometry/fast_models_validation
combos: [comb_0]
baselines: [raw]
prior_work: []
models:
  - {name: fast, sr: [outputs/fast/nano1_signal]}
  - {name: distilled_w0.5, sr: [outputs/fast/nano1_signal_distilled_w0.5]}
  - {name: distilled_w1.0, sr: [outputs/fast/nano1_signal_distilled_w1.0]}
  - {name: full, sr: [checkpoints/reference/sr-signal-x2.ckpt]}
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
