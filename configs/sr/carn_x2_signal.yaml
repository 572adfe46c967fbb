# 2x CARN on signal (photon count) images, log-normalised (lidarenh.preprocess.normalize).
# Only recordings that have a signal channel: the OS0-128 lab bag (its scan 1 held out for
# validation), the OS0-32 pcap, the KITTI clouds' intensity, and the simulator.
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/carn_x2_signal.yaml
trainer:
  max_epochs: 20
  max_time: "00:01:00:00"
  log_every_n_steps: 20
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: carn_x2_signal
model:
  net:
    class_path: lidarenh.nets.carn.CARN
    init_args:
      features: 32
      skip: bicubic         # learn the residual over bicubic
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.001
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 20               # = trainer.max_epochs
  edge_loss_weight: 0.1       # signal texture: also match gradients, not only pixel values
data:
  sources:
    - ../shared/data/bags/os0-128-lab-2scans
    - ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap
    - ../shared/data/spinning/kitti-raw-intensity
  holdout: [os0-128-lab-2scans:1]
  val_fraction: 0.0
  simulate:
    scene: lab-easy
    scans: 30
  store_dir: checkpoints/stores/sr_signal
  channel: signal
  scale: 2
  degradation: area
  crop: [32, 256]
  batch_size: 8
  num_workers: 1
  crops_per_scan: 4
