# Colorization in a few CPU minutes: simulate a short OS0-128 sequence (once; cached) and run
# the whole NoGAN schedule with the tiny colorizer. Stack after the trainer defaults:
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/quickstart.yaml
trainer:
  max_epochs: 5             # = the sum of model.phases epochs
  log_every_n_steps: 5
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: colorize
      version: quickstart
      default_hp_metric: false
  callbacks:                # the trainer defaults' list, monitoring the chroma error instead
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
    - class_path: lightning.pytorch.callbacks.RichProgressBar
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:              # the "tiny" preset: 0.13 M parameters
      widths: [8, 16, 32, 32]
      blocks: [1, 1, 1, 1]
      stem: 8
  critic:
    class_path: lidarenh.nets.critic.PatchCritic
    init_args:
      width: 16
      n_down: 3
  phases:
    - {name: generator, epochs: 3}
    - {name: critic, epochs: 1}
    - {name: gan, epochs: 1}
  lr: 0.002
  critic_lr: 0.0002
  ssim_weight: 0.5
  adversarial_weight: 0.05
data:
  simulate:
    scene: road
    scans: 12
  spec: lab                 # L = signal, a = near-IR contrast, b = reflectivity contrast
  crop: [64, 256]
  batch_size: 8
  num_workers: 1
  val_fraction: 0.2
  crops_per_scan: 8
