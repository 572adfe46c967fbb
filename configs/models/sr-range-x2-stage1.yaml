# sr-range-x2, stage 1 of 2: the convex 2x edge-keeping range SR (lidarenh.nets.edge_sr.EdgeSR:
# every output depth is a softmax-weighted choice among the valid LR depths of a 3x3 window, so
# no overshoot, holes never pull depths to 0, and L1 makes it pick one surface at an edge rather
# than a point between). configs/models/sr-range-x2.yaml fine-tunes this run's last.ckpt with
# the planar candidate on; that second run is the shipped model. The two commands, in order:
#   python train/sr.py fit --config configs/models/sr-range-x2-stage1.yaml
#   python train/sr.py fit --config configs/models/sr-range-x2.yaml
# Never trained on (data.holdout; the validation loader sees all three):
#   os1-128-city-3scans.bag:1  validation scan: model and loss choices were made on it only
#   os1-128-city-3scans.bag:2  test scan
#   os0-128-lab-2scans:1       test scan
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: 32-true
  max_epochs: 10
  max_steps: 40               # the shipped run stopped here (a 16-minute wall-clock limit): the
                              # step count makes that stop the same on any machine
  log_every_n_steps: 20
  check_val_every_n_epoch: 1
  default_root_dir: checkpoints
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr-range-x2-stage1   # the run folder stage 2 starts from
      default_hp_metric: false
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint   # the best by validation PSNR
      init_args:
        monitor: val/psnr
        mode: max
        save_top_k: 1
        filename: "best-epoch{epoch:03d}-psnr{val/psnr:.2f}"
        auto_insert_metric_name: false
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint   # every epoch: last.ckpt
      init_args:
        monitor: null
        save_top_k: 1
        save_last: true
        filename: "epoch{epoch:03d}"
        auto_insert_metric_name: false
    - class_path: lidarenh.training.interrupt.CheckpointOnInterrupt   # SIGTERM / Ctrl-C -> last.ckpt
    - class_path: lightning.pytorch.callbacks.LearningRateMonitor
      init_args:
        logging_interval: step
    - class_path: lightning.pytorch.callbacks.RichProgressBar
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
  store_dir: checkpoints/stores/sr_real_sim   # shared with the other range models
  channel: range
  scale: 2
  degradation: area
  crop: [32, 256]             # 32 rows: the 32-beam recordings fit too
  batch_size: 8
  num_workers: 1
  crops_per_scan: 2
