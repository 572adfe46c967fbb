# Fine-tune the reference colorizer on your own sensor's recording for a few CPU minutes,
# holding out one scan of it to measure the gain (weights-only init, not a resume):
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/finetune.yaml \
#       --data.sources '[my_run.bag]' --data.holdout '[my_run.bag:2]'
#   python eval/colorize_holdout.py checkpoints/reference/colorize.ckpt my_run.bag:2
#   python eval/colorize_holdout.py checkpoints/colorize/finetune/checkpoints/last.ckpt my_run.bag:2
# The defaults below are docs/training.md's worked example: the city bag (a sensor and scene the
# reference never saw), scans 0 and 1 for training, scan 2 held out. The network must be the
# reference's (same widths, the range-rank input), the spec its spec (lab4-range).
trainer:
  max_epochs: 4             # ~3-4 min on 2 CPU cores for a 3-scan recording
  log_every_n_steps: 5
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: colorize
      version: finetune
      default_hp_metric: false
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        monitor: null
        mode: min
        save_top_k: 1
        save_last: true
        filename: "epoch{epoch:03d}"
        auto_insert_metric_name: false
    - class_path: lidarenh.training.interrupt.CheckpointOnInterrupt
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:              # the reference's "small" preset
      widths: [16, 32, 64, 128]
      blocks: [1, 1, 2, 1]
      stem: 16
  init_from: checkpoints/reference/colorize.ckpt
  phases:
    - {name: generator, epochs: 4}
  lr: 0.0003                # a third of the from-scratch rate: adapt, do not forget
  cosine: true
  ssim_weight: 0.0
data:
  sources:
    - ../shared/data/bags/os1-128-city-3scans.bag
  holdout: ["os1-128-city-3scans.bag:2"]
  val_fraction: 0.0
  spec: lab4-range          # the reference's: range-corrected signal ranks, each scan's near field
  augment:
    gain: [0.8, 1.25]
    gamma: [0.8, 1.25]
    noise: [0.0, 0.03]
  crop: [32, 256]           # (full-width 32 x 1024 strips x 16: 0.702 on the example, worse)
  batch_size: 16
  num_workers: 1
  crops_per_scan: 64
  min_crop_valid: 0.3
