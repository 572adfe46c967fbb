# Stacked on configs/colorize/leave_one_out.yaml: colour spec version 3 (lab3-range, lidarenh.
# preprocess.colour_input): the lab2 target, but the network sees each return's rank within
# its scan of signal x max(range, 5 m)^2 (of reflectivity as it is where L is reflectivity)
# instead of L. Why: eval/studies/colour_range_rule.py and
# docs/reports/2026-12-24-colour-leave-one-out.md. near_field_m 5 is the r0 that rule fits
# leave one recording out on the real recordings each fold trains on (lab fold: OS0-32;
# OS0-32 fold: lab; city fold: both; 5 m in all three). The simulations are left out: their
# signal follows 1/range^2 at every range, against the real near field (each simulated scene
# fits r0 <= 2 m), so they would teach the input a law the real scans break.
# Hence more strips per scan (the real scans alone), 170 steps per fold as the 10 epochs end.
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/leave_one_out.yaml --config configs/colorize/range_rank.yaml \
#       --trainer.logger.init_args.version loo_range_city      # the city fold
#   FOREST= PREFIX=loo_range CONFIG2=configs/colorize/range_rank.yaml eval/studies/train_leave_one_out.sh  # all
#   python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models_range.yaml
# Never trained on: the fold's recording (data.holdout, set by the script); the simulated forest
# is never trained on by any fold (no simulations at all).
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:
      widths: [16, 32, 64, 128]
      blocks: [1, 1, 2, 1]
      stem: 16
data:
  spec: lab3-range
  holdout: [os1-128-city-3scans.bag]  # the city fold's
  simulations: []
  store_dir: checkpoints/stores/colour_loo_real
  crop: [32, 1024]
  crops_per_scan: 40
