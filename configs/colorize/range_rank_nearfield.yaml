# Stacked on configs/colorize/leave_one_out.yaml: the range-rank colorizer (colour spec 3, as
# configs/colorize/range_rank.yaml) trained on the real recordings AND the simulated scenes
# again, now simulated with the 5 m signal near field that the real OS0s show
# (lidarenh simulate --near-field-m; eval/studies/colour_range_rule.py), so the simulations teach the
# range-rank input the law the real scans follow. An experiment of issue 14, not the reference.
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/leave_one_out.yaml --config configs/colorize/range_rank_nearfield.yaml \
#       --trainer.logger.init_args.version loo_nearfield_city      # the city fold
#   FOREST="forest-3scans-near_field_m5.0-sensoros2-64, hall-3scans-near_field_m5.0-seed3-sensoros1-128, road-3scans-near_field_m5.0-seed7-sensoros2-128" \
#     PREFIX=loo_nearfield FOLDS=city CONFIG2=configs/colorize/range_rank_nearfield.yaml eval/studies/train_leave_one_out.sh
# Held out (data.holdout, set by the script): the fold's real recording, the near-field forest
# (the unseen scene) and two near-field scenes kept for fitting chroma gains
# (train/calibrate_chroma.py): the seeded hall and road, whose unseeded twins train.
# 16 epochs of 4 full-width strips per scan, the real scans drawn 10-15 times as often (about
# half the strips are real), ~240 steps for the city fold.
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:
      widths: [16, 32, 64, 128]
      blocks: [1, 1, 2, 1]
      stem: 16
      rank_input: false       # the input is already ranks
  phases:
    - {name: generator, epochs: 16}
trainer:
  max_epochs: 16
data:
  spec: lab3-range
  holdout: [os1-128-city-3scans.bag, forest-3scans-near_field_m5.0-sensoros2-64,
            hall-3scans-near_field_m5.0-seed3-sensoros1-128,
            road-3scans-near_field_m5.0-seed7-sensoros2-128]
  store_dir: checkpoints/stores/colour_loo_nearfield
  simulations:
    - {scene: road, scans: 5, sensor: os1-128, near_field_m: 5.0}
    - {scene: road, scans: 3, sensor: os2-128, seed: 7, near_field_m: 5.0}
    - {scene: hall, scans: 3, sensor: os1-128, seed: 3, near_field_m: 5.0}
    - {scene: lab-easy, scans: 5, sensor: os0-128, near_field_m: 5.0}
    - {scene: hall, scans: 5, sensor: os0-64, near_field_m: 5.0}
    - {scene: corridor, scans: 5, sensor: os1-64, near_field_m: 5.0}
    - {scene: lab-hard, scans: 5, sensor: os0-32, near_field_m: 5.0}
    - {scene: forest, scans: 3, sensor: os2-64, near_field_m: 5.0}
  crop: [32, 1024]
  crops_per_scan: 4
  source_weights: {os0-128-lab-2scans: 10, OS-0-32-U1_v2.2.0_1024x10: 15}
