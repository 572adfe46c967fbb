# Issue 14's downstream check for colour spec version 3: the paper's colour combinations
# (comb_1 = rng, sig, sig_c; comb_2 = rng, sig, sig_2r_c) with the previous reference colorizer
# (rank input, spec version 2), the range-rank colorizer (the city fold of
# configs/colorize/range_rank.yaml) and the present reference (that fold with its chroma gains
# fitted on the simulated validation scenes, configs/colorize/loo_models_range_calibrated.yaml);
# none saw the city bag or the simulated forest; the same signal SR for sig_2r. ORB, one
# KISS-ICP thread, simulated hall and corridor (20 scans each) and BALM's scans 60-69.
#   python eval/odometry.py --config configs/eval/colour_models_range.yaml --workers 2
# Inputs (git-ignored outputs/ and checkpoints/colorize/):
#   lidarenh simulate --scene hall --scans 20 --out outputs/sim/hall20
#   lidarenh simulate --scene corridor --scans 20 --out outputs/sim/corridor20
#   FOREST= PREFIX=loo_range FOLDS=city CONFIG2=configs/colorize/range_rank.yaml eval/studies/train_leave_one_out.sh
#   git show ef8068e:checkpoints/reference/colorize.ckpt > checkpoints/colorize/rank_reference.ckpt
#   git show 569d717:checkpoints/reference/colorize.ckpt > checkpoints/colorize/range_calibrated_reference.ckpt   # the reference of then (spec 3)
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm, first_scan: 60}
  - {path: outputs/sim/hall20, name: hall}
  - {path: outputs/sim/corridor20, name: corridor}
out: results/odometry/colour_models_range
combos: [rng_sig, comb_1, comb_2]
baselines: [raw, voxel]
prior_work: []
models:
  - name: rank
    sr: [checkpoints/reference/sr-signal-x2.ckpt]
    colorizer: checkpoints/colorize/rank_reference.ckpt
  - name: range_rank
    sr: [checkpoints/reference/sr-signal-x2.ckpt]
    colorizer: checkpoints/colorize/loo_range_city/checkpoints/last.ckpt
  - name: calibrated
    sr: [checkpoints/reference/sr-signal-x2.ckpt]
    colorizer: checkpoints/colorize/range_calibrated_reference.ckpt
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 1
