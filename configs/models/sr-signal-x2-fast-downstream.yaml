# sr-signal-x2-fast-downstream: the sensor-rate 2x signal SR (lidarenh.nets.fast_sr.FastSR
# "nano1", 740 parameters, as sr-signal-x2-fast) trained from scratch with the downstream-aware
# objective on real BALM frame pairs: the SR pixel and edge losses of scan t plus the
# keypoint-repeatability and descriptor terms between the 2x outputs of scans t and t + 1,
# whose relative poses come from BALM's poses.tum (docs/training.md, "The downstream-aware
# objective"). One command trains it (a few CPU minutes, plus preparing the store once):
#   python train/sr.py fit --config configs/models/sr-signal-x2-fast-downstream.yaml
# and these two make checkpoints/reference/sr-signal-x2-fast-downstream.ckpt and its ONNX folder:
#   python train/reference_checkpoint.py \
#       checkpoints/sr/sr-signal-x2-fast-downstream/checkpoints/last.ckpt \
#       checkpoints/reference/sr-signal-x2-fast-downstream.ckpt \
#       --config configs/models/sr-signal-x2-fast-downstream.yaml
#   lidarenh export checkpoints/reference/sr-signal-x2-fast-downstream.ckpt --format onnx \
#       --out checkpoints/reference/sr-signal-x2-fast-downstream --overwrite
# Trains on BALM scans 0-51 only (the source reads scans 0-57, its ring model fitted on them).
# Never trained on (data.holdout): BALM scans 52-57, the validation scans the objective's
# weights were chosen on; scans 58-69 are the test scans, never read in training. The choice
# and the test: docs/reports/2026-12-25-downstream-objective-balm.md.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: 32-true
  max_epochs: 10
  max_time: "00:00:30:00"     # a guard only
  log_every_n_steps: 20
  check_val_every_n_epoch: 10 # validate once, at the end
  num_sanity_val_steps: 0
  default_root_dir: checkpoints
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr-signal-x2-fast-downstream  # checkpoints/sr/sr-signal-x2-fast-downstream/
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
  repeatability_weight: 0.3   # corners of t found again near their match in t + 1, and back
  descriptor_weight: 0.0      # the InfoNCE descriptor term: off (it cost 6-11 dB on BALM 52-57)
  objective_scale: sampler    # score the 2x outputs of the native scans, as the sampler sees them
  objective:
    samples: 128              # corresponding pixels per pair in the descriptor term
    patch: 7
    temperature: 0.1
    radius_px: 3              # the judge's repeatability radius, native pixels
data:
  sources:
    - ../shared/data/real/balm-os0-64-70scans?scans=0-57
  holdout:
    - balm-os0-64-70scans:52-57
  val_fraction: 0.0
  store_dir: checkpoints/stores/sr_signal_downstream
  channel: signal
  scale: 2
  degradation: area
  crop: [32, 256]
  batch_size: 8
  num_workers: 0
  crops_per_scan: 8
  pairs: true                 # consecutive-scan pairs posed by the recording's poses.tum
