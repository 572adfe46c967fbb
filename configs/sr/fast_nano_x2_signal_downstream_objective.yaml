# FastSR "nano" x2 on signal trained with the downstream-aware objective (docs/training.md,
# "The downstream-aware objective"): the SR pixel L1 of scan t plus the keypoint-repeatability and
# descriptor terms between the enhanced scans t and t + 1 of the quickstart's simulated road
# sequence, whose relative poses come from the simulator's ground truth. A few CPU minutes:
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/fast_nano_x2_signal_downstream_objective.yaml
# The same model without the objective: --model.repeatability_weight 0 --model.descriptor_weight 0
# (the batches stay frame pairs; the loss is then exactly the plain SR loss).
trainer:
  max_epochs: 10
  log_every_n_steps: 5
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: fast_nano_x2_signal_downstream_objective
model:
  net:
    class_path: lidarenh.nets.fast_sr.FastSR
    init_args:
      features: 8
      blocks: 2
      groups: 2
      skip: bilinear
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.003
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 10               # = trainer.max_epochs
  repeatability_weight: 1.0   # corners of t found again near their match in t + 1, and back
  descriptor_weight: 0.5      # InfoNCE of 7 x 7 patch descriptors at corresponding pixels
  objective_scale: sampler    # score the 2x outputs of the native scans, as the sampler sees them
  objective:
    samples: 128              # corresponding pixels per pair in the descriptor term
    patch: 7
    temperature: 0.1
    radius_px: 3              # the judge's repeatability radius, native pixels
data:
  simulate:
    scene: road
    scans: 12
  channel: signal
  scale: 2
  degradation: area
  crop: [32, 256]
  batch_size: 8
  num_workers: 1
  val_fraction: 0.2
  crops_per_scan: 16
  pairs: true                 # consecutive-scan pairs posed by the recording's ground truth
