# fast_signal_scan_norm: the sensor-rate 2x signal SR of configs/models/sr-signal-x2-fast.yaml
# (FastSR "nano1", 740 parameters, the same data, split, steps and seed) wrapped in
# lidarenh.nets.scan_norm.ScanNormalized: each image is divided by its own level (the geometric
# mean of its valid pixels) and brought to `reference` before the network, and its output is
# scaled back, so the model answers in the units it is given (f(g x) = g f(x)) and the unit
# check never refuses it (docs/training.md, "A sensor in other units").
# One command trains it (a few CPU minutes, plus preparing the shared store once):
#   python train/sr.py fit --config configs/sr/fast_signal_scan_norm.yaml
# Its run folder: checkpoints/sr/fast_signal_scan_norm/. Measured against the plain model in
# docs/reports/2026-12-25-scan-normalised-signal.md.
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
      version: fast_signal_scan_norm  # the run folder: checkpoints/sr/fast_signal_scan_norm/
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
    class_path: lidarenh.nets.scan_norm.ScanNormalized
    init_args:
      net:
        class_path: lidarenh.nets.fast_sr.FastSR
        init_args:
          features: 8
          blocks: 1
          groups: 2
          skip: bilinear      # cheap to interpolate at run time; the net learns the rest
      transform: log1p        # = the signal normalisation (data.channel signal)
      norm_scale: 8192.0
      reference: 23000.0      # the median per-scan level of the training scans (TIERS x 256)
      level: geometric_mean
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
