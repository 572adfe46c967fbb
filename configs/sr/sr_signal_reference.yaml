# The reference signal x2 SR model (checkpoints/reference/sr-signal-x2.ckpt): CARN trained on
# REAL signal images (the TIERS OS0-128 8-bit PNGs, the BALM OS0-64 sequence's intensity, the
# OS0-128 lab bag) besides a few simulated scans, in lidarenh's signal units (log1p, 8192).
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml
# This is stage 1 of 3: sr_signal_reference_stage2.yaml, then _stage3.yaml, continue it (stacked
# after this file, see their headers), and the shipped file is stage 3's last.ckpt:
#   python train/reference_checkpoint.py \
#       checkpoints/sr/sr_signal_reference_stage3/checkpoints/last.ckpt \
#       checkpoints/reference/sr-signal-x2.ckpt --config configs/sr/sr_signal_reference_stage3.yaml
#   lidarenh export checkpoints/reference/sr-signal-x2.ckpt --format onnx \
#       --out checkpoints/reference/sr-signal-x2 --overwrite
# The model never saw the scans of data.holdout (they are the validation split):
#   TEST (scored in README, never used to choose anything): TIERS images 250-299 (a contiguous
#     block at the end of the recording) and BALM scans 60-69 (its last 10);
#   VALIDATION (used to choose settings): TIERS 200-224, BALM 52-57 and lab-bag scan 1.
# TIERS 225-249 and BALM 58-59 are never trained on either: a gap so that no training image is
# a near-duplicate neighbour of a test image.
# The schedule is fixed (max_epochs, cosine to zero) and the shipped model is last.ckpt.
trainer:
  max_epochs: 5
  max_time: "00:01:00:00"     # a guard only; 505 steps, 30 min on 2 busy shared cores
  log_every_n_steps: 20
  check_val_every_n_epoch: 5  # validate once, at the end (a full pass is 119 full scans)
  num_sanity_val_steps: 0
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr_signal_reference
model:
  net:
    class_path: lidarenh.nets.carn.CARN
    init_args:
      features: 32
      skip: bicubic           # learn the residual over bicubic
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.001
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 5                # = trainer.max_epochs
  edge_loss_weight: 0.1       # signal texture: also match gradients, not only pixel values
data:
  sources:
    - {path: ../shared/data/real/tiers-os0-128-signal-png, channel: signal, scale: 256}
    - ../shared/data/real/balm-os0-64-70scans
    - ../shared/data/bags/os0-128-lab-2scans
  holdout:
    - tiers-os0-128-signal-png:200-299
    - balm-os0-64-70scans:52-69
    - os0-128-lab-2scans:1
  val_fraction: 0.0
  source_weights:
    os0-128-lab-2scans: 8     # one training scan of 16-bit signal among 250 others
  simulate:
    scene: lab-easy
    scans: 8
  store_dir: checkpoints/stores/sr_signal_reference
  channel: signal
  scale: 2
  degradation: area
  crop: [32, 256]
  batch_size: 8
  num_workers: 1
  crops_per_scan: 3
