# sr-signal-x2, stage 3 of 3 (the shipped model): stage 2's last.ckpt (weights only) fine-tuned
# for PSNR, the score: loss log_l2 (the mean over crops of log10 MSE, = minus their mean PSNR /
# 10, so the TIERS crops' small residuals count as much as the lab and simulated scans' large
# ones), no edge loss, learning rate 3e-4 annealed to zero per step (cosine over the 5 x 514
# steps), TIERS drawn 6 times per epoch (BALM 3 times as in stage 2). Chosen on the validation
# scans (python eval/studies/signal_sr_table.py --sets validation) over MSE, 1 or 3 epochs and
# TIERS 3 times. Validation inside the run is off.
# The whole sequence, ending in the shipped file and its ONNX folder (each stage starts from
# the last.ckpt of the one before, weights only: model.init_from):
#   python train/sr.py fit --config configs/models/sr-signal-x2-stage1.yaml
#   python train/sr.py fit --config configs/models/sr-signal-x2-stage2.yaml
#   python train/sr.py fit --config configs/models/sr-signal-x2.yaml
#   python train/reference_checkpoint.py checkpoints/sr/sr-signal-x2/checkpoints/last.ckpt \
#       checkpoints/reference/sr-signal-x2.ckpt --config configs/models/sr-signal-x2.yaml
#   lidarenh export checkpoints/reference/sr-signal-x2.ckpt --format onnx \
#       --out checkpoints/reference/sr-signal-x2 --overwrite
# Never trained on (data.holdout, the same in every stage):
#   TEST (scored once, never used to choose anything): TIERS images 250-299 (a contiguous block
#     at the end of the recording) and BALM scans 60-69 (its last 10);
#   VALIDATION (where every setting was chosen): TIERS 200-224, BALM 52-57 and lab-bag scan 1.
# TIERS 225-249 and BALM 58-59 are never trained on either: a gap, so that no training image is
# a near-duplicate neighbour of a test image.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: 32-true
  max_epochs: 5
  max_time: "00:01:00:00"     # a guard only (2570 steps)
  log_every_n_steps: 20
  check_val_every_n_epoch: 1
  limit_val_batches: 0
  num_sanity_val_steps: 0
  default_root_dir: checkpoints
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr-signal-x2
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
  init_from: checkpoints/sr/sr-signal-x2-stage2/checkpoints/last.ckpt   # stage 2's run
  net:
    class_path: lidarenh.nets.carn.CARN
    init_args:
      features: 32
      skip: bicubic           # learn the residual over bicubic
  loss: log_l2                # PSNR is -10 log10(MSE), pooled as a mean over images
  edge_loss_weight: 0.0
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.0003
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 2570             # = the steps of max_epochs (scheduler_interval: step)
  scheduler_interval: step
data:
  sources:
    - {path: ../shared/data/real/tiers-os0-128-signal-png, channel: signal, scale: 256}
    - ../shared/data/real/balm-os0-64-70scans
    - ../shared/data/bags/os0-128-lab-2scans
  holdout:                    # never trained on: validation and test, see the header
    - tiers-os0-128-signal-png:200-299
    - balm-os0-64-70scans:52-69
    - os0-128-lab-2scans:1
  val_fraction: 0.0
  source_weights:
    os0-128-lab-2scans: 8     # one training scan of 16-bit signal among 250 others
    tiers-os0-128-signal-png: 6
    balm-os0-64-70scans: 3
  simulate:
    scene: lab-easy
    scans: 8
  store_dir: checkpoints/stores/sr_signal_reference   # one store for the three stages
  channel: signal
  scale: 2
  degradation: area
  crop: [32, 256]
  batch_size: 8
  num_workers: 1
  crops_per_scan: 3
