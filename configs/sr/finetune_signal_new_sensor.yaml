# Fine-tune the reference signal SR model (checkpoints/reference/sr-signal-x2.ckpt, trained on
# Ouster photon counts) for a sensor whose signal is in other units: here KITTI-raw's HDL-64E
# remission in [0, 1] (docs/training.md, "A sensor in other units"). The gain brings the new
# signal into the model's training range; it is measured on the training scans only (0-10),
# with lidarenh.io.gain.measured_gain, or read from the unit-mismatch sentence of
# eval/sr_quality.py on one of them:
#   python eval/sr_quality.py checkpoints/reference/sr-signal-x2.ckpt \
#       ../shared/data/spinning/kitti-raw-intensity/clouds:0
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/finetune_signal_new_sensor.yaml
# Scans 0-8 train, 9-10 validate; 11-21 are never read here and measure the result:
#   python eval/sr_quality.py checkpoints/sr/finetune_signal_new_sensor/checkpoints/last.ckpt \
#       "../shared/data/spinning/kitti-raw-intensity/clouds?signal_gain=7843:11" ...
# For your sensor: replace the source (keep ?signal_gain=G, G from the sentence), the hold-out,
# and init_from if you start from the fast model (then its net settings too).
trainer:
  max_epochs: 6
  max_time: "00:00:30:00"     # a guard only
  log_every_n_steps: 10
  num_sanity_val_steps: 0
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: finetune_signal_new_sensor
model:
  net:
    class_path: lidarenh.nets.carn.CARN
    init_args:
      features: 32            # the reference's network
      skip: bicubic
  init_from: checkpoints/reference/sr-signal-x2.ckpt
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.0002              # a fifth of the reference's: adapt, do not retrain
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 6                # = trainer.max_epochs
  edge_loss_weight: 0.1       # as the reference
data:
  sources:
    - ../shared/data/spinning/kitti-raw-intensity/clouds?signal_gain=7843&scans=0-10
  holdout: ["clouds:9-10"]
  val_fraction: 0.0
  channel: signal
  scale: 2
  degradation: area
  crop: [32, 256]
  batch_size: 8
  num_workers: 1
  crops_per_scan: 16
