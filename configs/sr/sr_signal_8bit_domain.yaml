# The reference signal config with the network in the paper's 8-bit domain (per-image 99th
# percentile = 255, gamma 1.5; lidarenh.nets.paper_domain) instead of lidarenh's signal units:
# the same data, hold-outs, schedule and loss, to choose the domain on the validation scans.
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml --config configs/sr/sr_signal_8bit_domain.yaml
trainer:
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: sr_signal_8bit_domain
model:
  net:
    class_path: lidarenh.nets.paper_domain.PaperDomainCARN
    init_args:
      features: 32
      skip: bicubic           # in the 8-bit domain
      percentile: 99.0
      gamma: 1.5
