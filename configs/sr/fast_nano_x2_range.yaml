# FastSR "nano" x2 on range (lidarenh.nets.fast_sr): the sensor-rate range model of issue 15
# (rng_rng2r), on exactly the data and split of configs/sr/edge_x2_range_carn.yaml (stack after
# it; it shares the prepared store), 1,108 parameters, a few CPU minutes:
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/edge_x2_range_carn.yaml --config configs/sr/fast_nano_x2_range.yaml
# Never trained on: os1-128-city-3scans.bag:1 (validation), :2 and os0-128-lab-2scans:1 (test).
trainer:
  max_epochs: 10
  max_time: "00:00:09:00"     # fits beside other training jobs on 2 shared cores
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: fast_nano_x2_range
model:
  net:
    class_path: lidarenh.nets.fast_sr.FastSR
    init_args:
      features: 8
      blocks: 2
      groups: 2
      skip: bilinear          # cheap to interpolate at run time; the net learns the rest
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.003               # a tiny network tolerates (and needs, in few steps) a higher rate
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 10               # = trainer.max_epochs
data:
  num_workers: 0
