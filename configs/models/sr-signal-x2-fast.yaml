# sr-signal-x2-fast: the sensor-rate 2x signal SR (lidarenh.nets.fast_sr.FastSR "nano1": one
# efficient residual unit over bilinear, 740 parameters) on the data and split of the signal
# reference (configs/models/sr-signal-x2-stage1.yaml; it shares that prepared store).
# One command trains it (a few CPU minutes, plus preparing the store once):
#   python train/sr.py fit --config configs/models/sr-signal-x2-fast.yaml
# and these two make checkpoints/reference/sr-signal-x2-fast.ckpt and its ONNX folder of the run:
#   python train/reference_checkpoint.py checkpoints/sr/sr-signal-x2-fast/checkpoints/last.ckpt \
#       checkpoints/reference/sr-signal-x2-fast.ckpt --config configs/models/sr-signal-x2-fast.yaml
#   lidarenh export checkpoints/reference/sr-signal-x2-fast.ckpt --format onnx \
#       --out checkpoints/reference/sr-signal-x2-fast --overwrite
# Never trained on (data.holdout): TIERS images 200-299, BALM scans 52-69, lab-bag scan 1.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: 32-true
  max_epochs: 10
  max_time: "00:00:09:00"     # a guard only
  log_every_n_steps: 20
  check_val_every_n_epoch: 10 # validate once, at the end
  num_sanity_val_steps: 0
  default_root_dir: checkpoints
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr-signal-x2-fast  # the run folder: checkpoints/sr/sr-signal-x2-fast/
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
    class_path: lidarenh.nets.fast_sr.FastSR
    init_args:
      features: 8
      blocks: 1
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
  num_workers: 0
  crops_per_scan: 3
