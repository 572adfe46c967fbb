# The price in accuracy of the fast colorizer (issue 15): comb_1 (rng, sig, sig_c) and comb_2
# (rng, sig, sig_2r_c) with the fast models and with the full reference models, on BALM's
# held-out scans 60-69 and the simulated hall and corridor; ORB on 2 levels, as the realtime
# runs; one KISS-ICP thread. The city bag has no signal channel, so neither comb runs there.
#   python eval/odometry.py --config configs/eval/fast_colour_models.yaml
# Inputs: the simulations of fast_models.yaml's header (git-ignored), the shipped fast signal
# model and the shipped fast colorizer, checkpoints/reference/colorize-fast: the city fold of
# configs/colorize/range_rank_tiny.yaml (the tiny preset's widths on the range-rank recipe),
# its chroma gains fitted on the same 7 simulated scenes as the reference's, made by
#   python train/reference_checkpoint.py checkpoints/colorize/loo_range_tiny_city/calibrated.ckpt \
#       checkpoints/reference/colorize-fast.ckpt --config configs/trainer/default.yaml \
#       --config configs/colorize/leave_one_out.yaml --config configs/colorize/range_rank.yaml \
#       --config configs/colorize/range_rank_tiny.yaml
#   lidarenh export checkpoints/reference/colorize-fast.ckpt --format onnx \
#       --out checkpoints/reference/colorize-fast
#   git show 569d717:checkpoints/reference/colorize.ckpt > checkpoints/colorize/range_calibrated_reference.ckpt   # the reference colorizer of these runs (spec 3)
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm, first_scan: 60}
  - {path: outputs/sim/hall20, name: hall}
  - {path: outputs/sim/corridor20, name: corridor}
out: results/odometry/fast_colour_models
combos: [comb_1, comb_2]
baselines: [raw]
prior_work: []
models:
  - {name: fast, sr: [checkpoints/reference/sr-signal-x2-fast], colorizer: checkpoints/reference/colorize-fast}
  - {name: full, sr: [checkpoints/reference/sr-signal-x2.ckpt], colorizer: checkpoints/colorize/range_calibrated_reference.ckpt}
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
