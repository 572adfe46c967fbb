# 2x edge-keeping range SR (lidarenh.nets.edge_sr.EdgeSR): every output depth is a softmax-
# weighted choice among the valid LR depths of a 3x3 window: no overshoot, holes never pull
# depths to 0, and L1 training makes it pick one surface at an edge rather than a point between.
# Stage 1 of the reference model checkpoints/reference/sr-range-x2.ckpt: configs/sr/
# edge_x2_range_plane.yaml fine-tunes this run's last.ckpt with the planar candidate on (the
# reference until then was this run's last.ckpt itself). Stack after the trainer defaults:
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/edge_x2_range.yaml
#
# Scans this model NEVER trains on (data.holdout; the validation loader sees all three):
#   os1-128-city-3scans.bag:1  validation scan: model and loss choices were made on it only
#   os1-128-city-3scans.bag:2  test scan (README table)
#   os0-128-lab-2scans:1       test scan (README table)
# The CARN row of every table comes from configs/sr/edge_x2_range_carn.yaml: the same data,
# split, epochs and schedule with the CARN network.
trainer:
  max_epochs: 10
  max_time: "00:00:16:00"
  log_every_n_steps: 20
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: edge_x2_range
model:
  net:
    class_path: lidarenh.nets.edge_sr.EdgeSR
    init_args:
      features: 32
      window: [3, 3]
      residual: 0.0           # pure convex combination: the 1 % gated correction changed
                              # nothing on the validation scan (MAE 0.3527 vs 0.3533 m) but
                              # bent planes (simulated wall: 2.1 cm vs 1.2 cm off the plane)
      degradation: area       # = data.degradation: where new pixels sit (bilinear prior)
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
  degradation: area
  crop: [32, 256]
  batch_size: 8
  num_workers: 1
  crops_per_scan: 2
