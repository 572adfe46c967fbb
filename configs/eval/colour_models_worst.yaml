# Issue 14's downstream check for the worst-case calibration: the paper's colour combinations
# (comb_1 = rng, sig, sig_c; comb_2 = rng, sig, sig_2r_c) with the spec-4 city fold calibrated
# by its pooled input mix (the previous reference) and by the worst validation scene (a grey,
# the reference now: configs/colorize/loo_models_range_worst.yaml); neither saw the city bag or
# any simulation; the same signal SR for sig_2r. ORB, one KISS-ICP thread, simulated hall and
# corridor (20 scans each) and BALM's scans 60-69, as configs/eval/colour_models_nearfield.yaml.
#   python eval/odometry.py --config configs/eval/colour_models_worst.yaml
# Inputs (git-ignored outputs/ and checkpoints/colorize/):
#   lidarenh simulate --scene hall --scans 20 --out outputs/sim/hall20
#   lidarenh simulate --scene corridor --scans 20 --out outputs/sim/corridor20
#   checkpoints/colorize/loo_nfest_city/{mixed,worst}.ckpt: see configs/colorize/loo_models_range_worst.yaml
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm, first_scan: 60}
  - {path: outputs/sim/hall20, name: hall}
  - {path: outputs/sim/corridor20, name: corridor}
out: results/odometry/colour_models_worst
combos: [rng_sig, comb_1, comb_2]
baselines: [raw, voxel]
prior_work: []
models:
  - name: pooled
    sr: [checkpoints/reference/sr-signal-x2.ckpt]
    colorizer: checkpoints/colorize/loo_nfest_city/mixed.ckpt
  - name: worst
    sr: [checkpoints/reference/sr-signal-x2.ckpt]
    colorizer: checkpoints/colorize/loo_nfest_city/worst.ckpt
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 1
