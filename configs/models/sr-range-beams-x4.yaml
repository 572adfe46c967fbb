# sr-range-beams-x4: 4x rows-only range SR, 32 -> 128 beams (lidarenh.nets.edge_sr.EdgeSR on LR
# images that keep every 4th beam and every column, degradation "beams", as a sensor with a
# quarter of the beams sees). One command trains it:
#   python train/sr.py fit --config configs/models/sr-range-beams-x4.yaml
# and these two make checkpoints/reference/sr-range-beams-x4.ckpt and its ONNX folder of the run:
#   python train/reference_checkpoint.py checkpoints/sr/sr-range-beams-x4/checkpoints/last.ckpt \
#       checkpoints/reference/sr-range-beams-x4.ckpt --config configs/models/sr-range-beams-x4.yaml
#   lidarenh export checkpoints/reference/sr-range-beams-x4.ckpt --format onnx \
#       --out checkpoints/reference/sr-range-beams-x4 --overwrite
# Never trained on (data.holdout; the validation loader sees all three):
#   os1-128-city-3scans.bag:1  validation scan
#   os1-128-city-3scans.bag:2  test scan
#   os0-128-lab-2scans:1       test scan
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: 32-true
  max_epochs: 10
  max_steps: 42               # the shipped run stopped here (a 16-minute wall-clock limit): the
                              # step count makes that stop the same on any machine
  log_every_n_steps: 20
  check_val_every_n_epoch: 1
  default_root_dir: checkpoints
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr-range-beams-x4  # the run folder: checkpoints/sr/sr-range-beams-x4/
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
      residual: 0.01
      degradation: beams      # = data.degradation: where new rows sit (linear prior)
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
  scale: 4
  degradation: beams
  crop: [32, 256]             # 32 rows: the 32-beam recordings fit too
  batch_size: 8
  num_workers: 1
  crops_per_scan: 2
