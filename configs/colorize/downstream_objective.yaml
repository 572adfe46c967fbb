# The tiny colorizer trained with the downstream-aware objective on consecutive-frame colour
# pairs (docs/training.md, "The downstream-aware objective"): the Harris-repeatability and
# descriptor terms act on the colorized sRGB the sampler detects on (each of R, G, B), beside
# the chroma loss. Pairs come from a simulated hall sequence posed by the simulator's ground
# truth (simulated once; cached); the last 20 % of its scans validate. Stack after the trainer
# defaults:
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/downstream_objective.yaml
# For your recordings: data.sources (with ground truth, or data.pose_files naming a trajectory
# file per recording, e.g. its KISS-ICP estimate) and data.holdout, as in finetune.yaml.
# What the objective buys and costs on held-out simulated hall and corridor sequences:
# eval/studies/colour_objective.py (docs/reports/2026-12-25-colour-objective.md).
trainer:
  max_epochs: 4
  log_every_n_steps: 5
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: colorize
      version: downstream_objective
      default_hp_metric: false
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:              # the "tiny" preset: 0.13 M parameters
      widths: [8, 16, 32, 32]
      blocks: [1, 1, 1, 1]
      stem: 8
  phases:
    - {name: generator, epochs: 4}
  lr: 0.001
  ssim_weight: 0.5
  repeatability_weight: 1.0   # corners of t found again within 3 px of their match in t + 1
  descriptor_weight: 0.5      # 7 x 7 patch descriptors of t nearest to their own match
  objective:
    samples: 128
    patch: 7
data:
  simulate:
    scene: hall
    scans: 10
  spec: lab                 # L = signal, a = near-IR contrast, b = reflectivity contrast
  pairs: true               # consecutive scans t, t + 1 with pixel correspondences
  crop: [32, 256]
  batch_size: 8
  num_workers: 1
  val_fraction: 0.2
  crops_per_scan: 8
