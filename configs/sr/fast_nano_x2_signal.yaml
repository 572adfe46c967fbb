# FastSR "nano" x2 on signal (lidarenh.nets.fast_sr): the sensor-rate model of issue 15, trained
# directly on the reference signal model's data and split (stack after sr_signal_reference.yaml,
# which it shares the prepared store with), ~1.4 k parameters, a few CPU minutes:
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml --config configs/sr/fast_nano_x2_signal.yaml
# Held-out quality next to the full model: eval/sr_quality.py on the BALM / TIERS test scans.
trainer:
  max_epochs: 10
  max_time: "00:00:09:00"     # fits beside other training jobs on 2 shared cores
  check_val_every_n_epoch: 10 # validate once, at the end
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: fast_nano_x2_signal_e10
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
