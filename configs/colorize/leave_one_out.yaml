# Colour spec version 2 (lab2: signal as the sampler sees it, per-scan percentile-rank chroma
# of near-IR and reflectivity), trained on every real recording with near-IR and reflectivity
# but one, and on simulated scenes of varied lighting (sun / indoor lamps) and sensor models,
# with gain / gamma / noise / no-signal augmentations of L. eval/studies/train_leave_one_out.sh runs
# it once per real recording, holding that recording out (data.holdout, set on its command
# line) together with the simulated forest:
#   python train/colorize.py fit --config configs/trainer/default.yaml \
#       --config configs/colorize/leave_one_out.yaml \
#       --data.holdout '[os1-128-city-3scans.bag, forest-3scans-sensoros2-64]' \
#       --trainer.logger.init_args.version loo_city
# Scores: python eval/colorize_holdout.py --leave-one-out configs/eval/loo_models.yaml
trainer:
  max_epochs: 10            # = the sum of model.phases epochs (CPU-sized: ~10 min on 2 cores)
  log_every_n_steps: 10
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: colorize
      version: leave_one_out
      default_hp_metric: false
  callbacks:
    # as in deoldify_small.yaml: an unmonitored checkpoint every epoch, so last.ckpt is the
    # end of the fixed schedule (what the leave-one-out scores use: no model selection on the
    # held-out recording)
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        monitor: null
        mode: min
        save_top_k: 1
        save_last: true
        filename: "epoch{epoch:03d}"
        auto_insert_metric_name: false
    - class_path: lidarenh.training.interrupt.CheckpointOnInterrupt
    - class_path: lightning.pytorch.callbacks.LearningRateMonitor
      init_args:
        logging_interval: epoch
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:              # the "small" preset
      widths: [16, 32, 64, 128]
      blocks: [1, 1, 2, 1]
      stem: 16
  phases:
    - {name: generator, epochs: 10}   # pixel loss only: no critic on a 10-minute budget
  lr: 0.001
  cosine: true
  ssim_weight: 0.0
data:
  sources:
    - ../shared/data/bags/os1-128-city-3scans.bag     # OS1-128 street, no signal (fallback L)
    - ../shared/data/bags/os0-128-lab-2scans          # OS0-128 lab (the OSF holds the same scans)
    - ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap  # OS0-32, one scan
  holdout: [os1-128-city-3scans.bag, forest-3scans-sensoros2-64]
  val_fraction: 0.0
  store_dir: checkpoints/stores/colour_loo   # one store for every fold: only the split differs
  simulations:              # scene x lighting x sensor model; simulated once, kept in store_dir
    - {scene: road, scans: 5, sensor: os1-128}
    - {scene: road, scans: 3, sensor: os2-128, seed: 7}
    - {scene: hall, scans: 3, sensor: os1-128, seed: 3}
    - {scene: lab-easy, scans: 5, sensor: os0-128}
    - {scene: hall, scans: 5, sensor: os0-64}
    - {scene: corridor, scans: 5, sensor: os1-64}
    - {scene: lab-hard, scans: 5, sensor: os0-32}
    - {scene: forest, scans: 3, sensor: os2-64}   # held out in every fold: the unseen scene
  spec: lab2
  augment:
    gain: [0.6, 1.4]
    gamma: [0.6, 1.6]
    noise: [0.0, 0.05]
    fallback_rate: 0.3      # a third of the crops show reflectivity as L, as the city bag does
  crop: [32, 256]           # 32 rows: the OS0-32 scans are 32 x 1024
  batch_size: 16
  num_workers: 1
  crops_per_scan: 16
  source_weights: {os0-128-lab-2scans: 3, OS-0-32-U1_v2.2.0_1024x10: 4}
  min_crop_valid: 0.3
