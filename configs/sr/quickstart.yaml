# README's fresh-machine job: simulate a short OS0-128 sequence (once; cached) and train a small
# 2x CARN on its range images for a few CPU minutes. Stack after the trainer defaults:
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/quickstart.yaml
trainer:
  max_epochs: 16
  log_every_n_steps: 5
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: quickstart
model:
  net:
    class_path: lidarenh.nets.carn.CARN
    init_args:
      features: 32          # a quarter of the paper's compute, enough for a first model
      skip: bicubic         # learn the residual over bicubic: converges in few CPU steps
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.001
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 16             # = trainer.max_epochs
  edge_loss_weight: 0.0
data:
  simulate:
    scene: road
    scans: 12
  channel: range
  scale: 2
  degradation: area
  crop: [32, 256]
  batch_size: 8
  num_workers: 1
  val_fraction: 0.2
  crops_per_scan: 16
