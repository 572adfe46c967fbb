# CARN on exactly the data, split, epochs and schedule of configs/sr/edge_beams_x2_range.yaml
# (x2 beams, rows only): the CARN row of the beam tables.
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/edge_beams_x2_range_carn.yaml
# Never trained on: os1-128-city-3scans.bag:1 (validation), :2 and os0-128-lab-2scans:1 (test).
trainer:
  max_epochs: 10
  max_time: "00:00:16:00"
  log_every_n_steps: 20
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: edge_beams_x2_range_carn
model:
  net:
    class_path: lidarenh.nets.carn.CARN
    init_args:
      features: 32
      skip: bicubic           # as configs/sr/carn_x2_range.yaml
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.001
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 10               # = trainer.max_epochs
  edge_loss_weight: 0.0       # masked L1 of range in units of 100 m = L1 in metres / 100
data:
  sources:
    - ../shared/data/bags/os1-128-city-3scans.bag
    - ../shared/data/bags/os0-128-lab-2scans
    - ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    - ../shared/data/spinning/nuscenes
    - ../shared/data/spinning/hilti
    - ../shared/data/spinning/kitti-raw-intensity
  holdout: [os1-128-city-3scans.bag:1, os1-128-city-3scans.bag:2, os0-128-lab-2scans:1]
  val_fraction: 0.0
  simulate:
    scene: road
    scans: 30
    sensor: os1-128
  store_dir: checkpoints/stores/sr_real_sim
  channel: range
  scale: 2
  degradation: beams
  crop: [32, 256]
  batch_size: 8
  num_workers: 1
  crops_per_scan: 2
