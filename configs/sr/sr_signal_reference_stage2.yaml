# Stage 2 of the reference signal x2 SR model: continue sr_signal_reference.yaml's last.ckpt
# (weights only) for 2 more epochs at half the learning rate, with the TIERS and BALM images
# repeated 3 times per epoch (their small residuals were outweighed by the lab and simulated
# scans' large ones). Same data, same hold-outs (data.holdout: never trained on).
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml \
#       --config configs/sr/sr_signal_reference_stage2.yaml
# Validation inside the run is off (the validation scans are scored by eval/sr_quality.py).
trainer:
  max_epochs: 2
  check_val_every_n_epoch: 1
  limit_val_batches: 0
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr_signal_reference_stage2
model:
  init_from: checkpoints/sr/sr_signal_reference/checkpoints/last.ckpt
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.0005
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 2                # = trainer.max_epochs
data:
  holdout:                  # as in sr_signal_reference.yaml (restated: the scans never seen)
    - tiers-os0-128-signal-png:200-299
    - balm-os0-64-70scans:52-69
    - os0-128-lab-2scans:1
  source_weights:
    os0-128-lab-2scans: 8
    tiers-os0-128-signal-png: 3
    balm-os0-64-70scans: 3
