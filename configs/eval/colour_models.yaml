# Issue 14's downstream check: the paper's colour combinations (comb_1 = rng, sig, sig_c;
# comb_2 = rng, sig, sig_2r_c) with the previous reference colorizer (luminance input: the city
# fold of configs/colorize/leave_one_out.yaml, same weights) against the reference after it
# (rank input, the city fold of configs/colorize/rank_input.yaml); both never saw the city bag
# or the simulated forest; the same signal SR for sig_2r. ORB, one KISS-ICP
# thread, simulated hall and corridor (20 scans each) and BALM's scans 60-69.
#   python eval/odometry.py --config configs/eval/colour_models.yaml --workers 2
# Inputs (git-ignored outputs/):
#   lidarenh simulate --scene hall --scans 20 --out outputs/sim/hall20
#   lidarenh simulate --scene corridor --scans 20 --out outputs/sim/corridor20
#   FOLDS=city eval/studies/train_leave_one_out.sh   # checkpoints/colorize/loo_city (the luminance one)
#   git show ef8068e:checkpoints/reference/colorize.ckpt > checkpoints/colorize/rank_reference.ckpt
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm, first_scan: 60}
  - {path: outputs/sim/hall20, name: hall}
  - {path: outputs/sim/corridor20, name: corridor}
out: results/odometry/colour_models
combos: [rng_sig, comb_1, comb_2]
baselines: [raw, voxel]
prior_work: []
models:
  - name: luminance
    sr: [checkpoints/reference/sr-signal-x2.ckpt]
    colorizer: checkpoints/colorize/loo_city/checkpoints/last.ckpt
  - name: rank
    sr: [checkpoints/reference/sr-signal-x2.ckpt]
    colorizer: checkpoints/colorize/rank_reference.ckpt
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 1
