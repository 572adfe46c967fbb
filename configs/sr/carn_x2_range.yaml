# 2x CARN on range images: the simulator plus the real recordings in ../shared/data, with the
# held-out scans (city scan 2, lab scan 1) as the validation set, so val/* are the held-out
# numbers. Stack after the trainer defaults (run from the project root):
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/carn_x2_range.yaml
trainer:
  max_epochs: 20
  max_time: "00:00:55:00"     # CPU budget; stops cleanly (checkpoint saved) when reached
  log_every_n_steps: 20
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: carn_x2_range
model:
  net:
    class_path: lidarenh.nets.carn.CARN
    init_args:
      features: 32            # half the paper's width: a CPU hour of training reaches it
      skip: bicubic           # residual over bicubic (beat residual over nearest on held-out scans)
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.001
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 20               # = trainer.max_epochs
  edge_loss_weight: 0.0
data:
  sources:
    - ../shared/data/bags/os1-128-city-3scans.bag
    - ../shared/data/bags/os0-128-lab-2scans
    - ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    - ../shared/data/spinning/nuscenes
    - ../shared/data/spinning/hilti
    - ../shared/data/spinning/kitti-raw-intensity
  holdout: [os1-128-city-3scans.bag:2, os0-128-lab-2scans:1]
  val_fraction: 0.0
  simulate:
    scene: road
    scans: 30
    sensor: os1-128
  store_dir: checkpoints/stores/sr_real_sim
  channel: range
  scale: 2
  degradation: area
  crop: [32, 256]             # 32 rows: the 32-beam recordings fit too
  batch_size: 8
  num_workers: 1
  crops_per_scan: 4
