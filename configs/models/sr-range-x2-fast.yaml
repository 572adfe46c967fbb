# sr-range-x2-fast: the sensor-rate 2x range SR of comb rng_rng2r (lidarenh.nets.fast_sr.FastSR,
# one efficient residual unit whose output is a gated choice between nearest and hole-skipping
# bilinear depths; 740 parameters), distilled from checkpoints/reference/sr-range-x2.ckpt.
# One command trains it (a few CPU minutes, plus preparing the store once):
#   python train/sr.py fit --config configs/models/sr-range-x2-fast.yaml
# and these two make checkpoints/reference/sr-range-x2-fast.ckpt and its ONNX folder of the run:
#   python train/reference_checkpoint.py checkpoints/sr/sr-range-x2-fast/checkpoints/last.ckpt \
#       checkpoints/reference/sr-range-x2-fast.ckpt --config configs/models/sr-range-x2-fast.yaml
#   lidarenh export checkpoints/reference/sr-range-x2-fast.ckpt --format onnx \
#       --out checkpoints/reference/sr-range-x2-fast --overwrite
# Never trained on (data.holdout): os1-128-city-3scans.bag:1 (validation), :2 and
# os0-128-lab-2scans:1 (test); no BALM scan. The teacher trained on the same split.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: 32-true
  max_epochs: 10
  max_time: "00:00:20:00"     # a guard only: the teacher's forward passes cost the most
  log_every_n_steps: 20
  check_val_every_n_epoch: 1
  default_root_dir: checkpoints
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr-range-x2-fast   # the run folder: checkpoints/sr/sr-range-x2-fast/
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
      combine: gate
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.003               # a tiny network tolerates (and needs, in few steps) a higher rate
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 10               # = trainer.max_epochs
  edge_loss_weight: 0.0       # masked L1 of range in units of 100 m = L1 in metres / 100
  teacher: checkpoints/reference/sr-range-x2.ckpt   # lidarenh.training.distill
  teacher_weight: 0.5         # half the loss on the ground truth, half on the teacher's output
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
  num_workers: 0
  crops_per_scan: 2
