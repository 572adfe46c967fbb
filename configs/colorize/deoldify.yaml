# DeOldify's "deep" generator size (ResNet-34-like encoder, 34 M parameters): a GPU config.
# Same data as deoldify_small; full 128 x 1024 scans work as they are (no square resizing).
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/deoldify.yaml --trainer.accelerator gpu
trainer:
  max_epochs: 40
  precision: 16-mixed
  log_every_n_steps: 20
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: colorize
      version: deoldify
      default_hp_metric: false
  callbacks:
    # Lightning 2.6 writes last.ckpt only when a checkpoint is saved in the same step, and a
    # monitored one saves only on improvement: this unmonitored one saves every epoch, so
    # last.ckpt is really the last epoch (what --ckpt_path last resumes). Every key is set:
    # jsonargparse merges this item into the trainer defaults' first callback.
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        monitor: null
        mode: min
        save_top_k: 1
        save_last: true
        filename: "epoch{epoch:03d}"
        auto_insert_metric_name: false
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        monitor: val/chroma_l1
        mode: min
        save_top_k: 1
        filename: "best-epoch{epoch:03d}-l1{val/chroma_l1:.2f}"
        auto_insert_metric_name: false
    - class_path: lidarenh.training.interrupt.CheckpointOnInterrupt
    - class_path: lightning.pytorch.callbacks.LearningRateMonitor
      init_args:
        logging_interval: epoch
    - class_path: lightning.pytorch.callbacks.RichProgressBar
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:              # the "deoldify" preset
      widths: [64, 128, 256, 512]
      blocks: [3, 4, 6, 3]
      stem: 32
  critic:
    class_path: lidarenh.nets.critic.PatchCritic
    init_args:
      width: 64
      n_down: 3
      dropout: 0.15
  phases:
    - {name: generator, epochs: 30}
    - {name: critic, epochs: 5}
    - {name: gan, epochs: 5}
  lr: 0.0005
  critic_lr: 0.0002
  ssim_weight: 0.5
  adversarial_weight: 0.05
data:
  sources:
    - ../shared/data/bags/os1-128-city-3scans.bag
    - ../shared/data/bags/os0-128-lab-2scans
  holdout: ["os1-128-city-3scans.bag:2", "os0-128-lab-2scans:1"]
  val_fraction: 0.0
  simulate:
    scene: road
    scans: 60
  spec: lab
  crop: [128, 512]
  batch_size: 16
  num_workers: 4
  crops_per_scan: 8
