# Stacked on configs/colorize/leave_one_out.yaml: colour spec version 4 (lab4-range): the
# range-rank input of range_rank.yaml (each return's rank within its scan of
# signal x max(range, r0)^2; reflectivity as it is where L is reflectivity), with r0 measured on
# each scan itself (lidarenh.preprocess.colour_input.estimate_near_field_m: neighbouring returns
# on one surface, the law signal ~ 1 / max(range, r0)^2 that misses their signal steps least)
# instead of a fixed 5 m. Why: on the 7 simulated validation scenes (the chroma gains' scenes;
# no fold trains on them) the fixed 5 m costs the range-rank city fold its b: 17.4 Lab at 5 m,
# 7.4 at the simulator's own 0 m (chroma ratio 0.775 -> 0.596, calibrated fold). The estimate
# was checked on scans whose near field is known: 0 m on every scan of 6 of those 7 scenes (2 m
# on the corridor), 3-5 m on 20 of the 31 scans of the same scenes simulated with a 5 m near
# field, and it reads 2-4 m on the real OS0 recordings (lab 2, OS0-32 4, BALM 4).
# Everything else as range_rank.yaml: real recordings only, 40 strips per scan, 10 epochs.
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/leave_one_out.yaml --config configs/colorize/range_rank_estimated.yaml \
#       --trainer.logger.init_args.version loo_nfest_city      # the city fold (the reference)
#   FOREST= PREFIX=loo_nfest CONFIG2=configs/colorize/range_rank_estimated.yaml eval/studies/train_leave_one_out.sh  # all
#   python eval/colorize_holdout.py --leave-one-out configs/colorize/loo_models_range_estimated.yaml
# Never trained on: the fold's recording (data.holdout, set by the script); no simulation.
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:
      widths: [16, 32, 64, 128]
      blocks: [1, 1, 2, 1]
      stem: 16
      rank_input: false       # the input is already ranks
data:
  spec: lab4-range
  holdout: [os1-128-city-3scans.bag]  # the city fold's
  simulations: []
  store_dir: checkpoints/stores/colour_loo_real
  crop: [32, 1024]
  crops_per_scan: 40
