# sr-range-x2, stage 2 of 2 (the shipped model): configs/models/sr-range-x2-stage1.yaml's convex
# EdgeSR (its last.ckpt, weights only: model.init_from) fine-tuned with the planar candidate on
# (EdgeSR plane=True: a plane fitted in inverse range over the window's returns on the centre's
# surface, so a new ray follows a slanted surface and extends it half a pixel past its last
# return). The head keeps its shape: the new logit is the convex model's unused (zero) residual
# channel, so the fine-tune starts at the convex model plus a 30 % share for the new candidate.
# Run stage 1 first; the whole sequence, ending in the shipped file and its ONNX folder:
#   python train/sr.py fit --config configs/models/sr-range-x2-stage1.yaml
#   python train/sr.py fit --config configs/models/sr-range-x2.yaml
#   python train/reference_checkpoint.py checkpoints/sr/sr-range-x2/checkpoints/last.ckpt \
#       checkpoints/reference/sr-range-x2.ckpt --config configs/models/sr-range-x2.yaml
#   lidarenh export checkpoints/reference/sr-range-x2.ckpt --format onnx \
#       --out checkpoints/reference/sr-range-x2 --overwrite
# Validation inside the run is off: the choices were made with eval/sr_quality.py on the
# validation scan city 1 only. Never trained on (data.holdout):
#   os1-128-city-3scans.bag:1  validation scan
#   os1-128-city-3scans.bag:2  test scan
#   os0-128-lab-2scans:1       test scan
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: 32-true
  max_epochs: 6
  max_time: "00:00:12:00"     # a guard only
  log_every_n_steps: 20
  check_val_every_n_epoch: 1
  limit_val_batches: 0
  default_root_dir: checkpoints
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr-range-x2    # the run folder: checkpoints/sr/sr-range-x2/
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
  init_from: checkpoints/sr/sr-range-x2-stage1/checkpoints/last.ckpt   # stage 1's run
  net:
    class_path: lidarenh.nets.edge_sr.EdgeSR
    init_args:
      features: 32
      window: [3, 3]
      residual: 0.0
      degradation: area       # = data.degradation
      plane: true
      plane_tolerance: 0.1    # validation scan, the candidate alone: MAE 0.299 / 0.276 / 0.277 /
                              # 0.293 m at 5 / 10 / 20 / 40 % (nearest 0.602)
      plane_prior: 0.3        # validation scan after this fine-tune: MAE 0.3324 m, flying 12.5 %
                              # (0.05: 0.3337 m, 12.6 %; 12 epochs instead of 6: 0.3322 m)
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.0005
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 6                # = trainer.max_epochs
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
