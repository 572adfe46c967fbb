# Stacked on configs/colorize/leave_one_out.yaml: the colorizer sees each pixel's rank within
# its image instead of its luminance (data.spec lab2-rank,
# lidarenh.preprocess.colour_input.luminance_ranks). The lab2 target's b is the per-scan rank of reflectivity, and a sensor's
# reflectivity ranks follow its signal ranks far more closely than any absolute signal level
# carries over between sensors: on the real recordings, b = rank(L) with a = 0 and no network
# at all already scores a chroma ratio of 0.77 (lab), 0.86 (OS0-32) and 0.54 (city), against
# 0.96 / 1.00 / 0.92 for the luminance-input models.
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/leave_one_out.yaml --config configs/colorize/rank_input.yaml \
#       --trainer.logger.init_args.version loo_rank_w_city      # the city fold
#   PREFIX=loo_rank_w CONFIG2=configs/colorize/rank_input.yaml eval/studies/train_leave_one_out.sh  # all
#   python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models_rank.yaml
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:
      widths: [16, 32, 64, 128]
      blocks: [1, 1, 2, 1]
      stem: 16
data:
  spec: lab2-rank
  holdout: [os1-128-city-3scans.bag, forest-3scans-sensoros2-64]  # the city fold's
  # full-width strips (as many pixels per scan as 16 crops of 32 x 256): a crop's ranks are
  # then closer to the ranks of the whole scan, which is what the network sees at inference
  crop: [32, 1024]
  crops_per_scan: 4
