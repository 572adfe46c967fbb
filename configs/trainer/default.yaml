# Trainer defaults for every training run (stack a model config after this one):
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/quickstart.yaml
# A run writes everything under checkpoints/<name>/<version>/: TensorBoard events, the resolved
# config.yaml, checkpoints/last.ckpt and the best checkpoint by the monitored metric.
# Same config again + `--ckpt_path last` resumes that run. GPUs: --trainer.accelerator gpu
# --trainer.devices N (--trainer.strategy ddp, --trainer.num_nodes M for several machines);
# val/* metrics are pooled over all processes. --trainer.enable_progress_bar=false and
# --trainer.logger false leave out the RichProgressBar / LearningRateMonitor listed below.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: 32-true
  max_epochs: 50
  log_every_n_steps: 10
  check_val_every_n_epoch: 1
  default_root_dir: checkpoints
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: default        # the run folder; the model configs name their own
      default_hp_metric: false
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint   # the best by validation PSNR
      init_args:
        monitor: val/psnr
        mode: max
        save_top_k: 1
        filename: "best-epoch{epoch:03d}-psnr{val/psnr:.2f}"
        auto_insert_metric_name: false
    # Lightning 2.6 writes last.ckpt only in a step where a checkpoint is saved, and a monitored
    # checkpoint saves only on improvement: this unmonitored one saves every epoch, so
    # checkpoints/last.ckpt really is the last epoch (what --ckpt_path last resumes). It comes
    # after the monitored one, so last.ckpt already holds the epoch's best val/psnr score.
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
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
