# The fast colorizer (issue 15): configs/colorize/range_rank.yaml (colour spec lab3-range, the
# real recordings only, the same data, split and 10-epoch schedule) with the tiny preset's
# widths (lidarenh.nets.colorizer PRESETS["tiny"]: 127 k parameters, 3.6 GFLOPs per 128 x 1024
# frame), trained directly, no choice made on any scored recording. Stack it last:
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/leave_one_out.yaml --config configs/colorize/range_rank.yaml \
#       --config configs/colorize/range_rank_tiny.yaml \
#       --trainer.logger.init_args.version loo_range_tiny_city   # the city fold, 10.5 min on a core
#   FOREST= PREFIX=loo_range_tiny CONFIG2=configs/colorize/range_rank.yaml \
#       eval/studies/train_leave_one_out.sh --config configs/colorize/range_rank_tiny.yaml  # every fold
# then its chroma gains on the 7 simulated validation scenes, exactly as the reference's
# (configs/colorize/loo_models_range_calibrated.yaml's header, PREFIX loo_range_tiny), and
#   python eval/colorize_holdout.py --leave-one-out configs/colorize/loo_models_range_tiny_calibrated.yaml
# The city fold ships as checkpoints/reference/colorize-fast (configs/eval/fast_colour_models.yaml's
# header makes it). Never trained on: the fold's recording (the city fold: os1-128-city-3scans.bag), and no
# simulation (the forest included).
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:
      widths: [8, 16, 32, 32]
      blocks: [1, 1, 1, 1]
      stem: 8
