# Stacked on configs/colorize/leave_one_out.yaml and configs/colorize/range_rank.yaml: the same
# range-rank colorizer (colour spec version 3) with the two simulated road sequences of
# leave_one_out.yaml added back, the only simulated scenes whose signal agrees with the 5 m near
# field (eval/studies/colour_range_rule.py on them: 0.626 and 0.605 at r0 = 5 against 0.601 and 0.593
# at their best; every indoor one loses 0.15-0.33), so sunlit surfaces and sky show the
# network near-IR (a) outdoors. Made after the forest's a had been seen failing with real scans
# only (README): a second try, not a blind choice.
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/leave_one_out.yaml --config configs/colorize/range_rank.yaml \
#       --config configs/colorize/range_rank_outdoor.yaml --trainer.logger.init_args.version loo_range_road_city
#   FOREST= PREFIX=loo_range_road CONFIG2=configs/colorize/range_rank.yaml \
#       eval/studies/train_leave_one_out.sh --config configs/colorize/range_rank_outdoor.yaml   # all folds
data:
  simulations:
    - {scene: road, scans: 5, sensor: os1-128}
    - {scene: road, scans: 3, sensor: os2-128, seed: 7}
  store_dir: checkpoints/stores/colour_loo_real_road
  crops_per_scan: 20
