# colorize: the reference colorizer (DeOldify-style lidarenh.nets.colorizer.Colorizer, the
# "small" preset) with colour spec lab4-range: the lab pseudo-colour target, and the network
# sees each return's rank within its scan of signal x max(range, r0)^2, r0 the scan's own near
# field (lidarenh.preprocess.colour_input.estimate_near_field_m; reflectivity as it is where L
# is reflectivity). Trained on the real recordings but the city bag, 10 epochs.
# The shipped model is this run plus a chroma calibration, so it takes more than one command.
# Train (CPU minutes):
#   python train/colorize.py fit --config configs/models/colorize.yaml
# Simulate the 7 validation scenes the calibration is fitted on (no training run sees them):
#   S=checkpoints/stores/colour_loo/sim
#   lidarenh simulate --scene road --scans 5 --sensor os1-128 --out $S/road-5scans-sensoros1-128
#   lidarenh simulate --scene road --scans 3 --sensor os2-128 --seed 7 --out $S/road-3scans-seed7-sensoros2-128
#   lidarenh simulate --scene hall --scans 3 --sensor os1-128 --seed 3 --out $S/hall-3scans-seed3-sensoros1-128
#   lidarenh simulate --scene lab-easy --scans 5 --sensor os0-128 --out $S/lab-easy-5scans-sensoros0-128
#   lidarenh simulate --scene hall --scans 5 --sensor os0-64 --out $S/hall-5scans-sensoros0-64
#   lidarenh simulate --scene corridor --scans 5 --sensor os1-64 --out $S/corridor-5scans-sensoros1-64
#   lidarenh simulate --scene lab-hard --scans 5 --sensor os0-32 --out $S/lab-hard-5scans-sensoros0-32
# Fit the a / b gains and input mix by the worst of those scenes (train/calibrate_chroma.py
# --mix --objective worst), then strip and export:
#   python train/calibrate_chroma.py checkpoints/colorize/colorize/checkpoints/last.ckpt \
#       checkpoints/colorize/colorize/worst.ckpt --mix --objective worst \
#       --on $S/road-5scans-sensoros1-128 $S/road-3scans-seed7-sensoros2-128 \
#       $S/hall-3scans-seed3-sensoros1-128 $S/lab-easy-5scans-sensoros0-128 $S/hall-5scans-sensoros0-64 \
#       $S/corridor-5scans-sensoros1-64 $S/lab-hard-5scans-sensoros0-32
#   python train/reference_checkpoint.py checkpoints/colorize/colorize/worst.ckpt \
#       checkpoints/reference/colorize.ckpt --config configs/models/colorize.yaml
#   lidarenh export checkpoints/reference/colorize.ckpt --format onnx \
#       --out checkpoints/reference/colorize --overwrite
# The other folds of the leave-one-recording-out study (eval/studies/train_leave_one_out.sh)
# run this config with another data.holdout. Never trained on: the city bag, and no simulation.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: 32-true
  max_epochs: 10              # = the sum of model.phases epochs
  log_every_n_steps: 10
  check_val_every_n_epoch: 1
  default_root_dir: checkpoints
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: colorize
      version: colorize
      default_hp_metric: false
  callbacks:
    # an unmonitored checkpoint every epoch: last.ckpt is the end of the fixed schedule (no
    # model selection on a held-out recording)
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        monitor: null
        mode: min
        save_top_k: 1
        save_last: true
        filename: "epoch{epoch:03d}"
        auto_insert_metric_name: false
    - class_path: lidarenh.training.interrupt.CheckpointOnInterrupt   # SIGTERM / Ctrl-C -> last.ckpt
    - class_path: lightning.pytorch.callbacks.LearningRateMonitor
      init_args:
        logging_interval: epoch
model:
  net:
    class_path: lidarenh.nets.colorizer.Colorizer
    init_args:                # the "small" preset: 1.2 M parameters
      widths: [16, 32, 64, 128]
      blocks: [1, 1, 2, 1]
      stem: 16
  phases:
    - {name: generator, epochs: 10}   # pixel loss only: no critic on a CPU budget
  lr: 0.001
  cosine: true
  ssim_weight: 0.0
data:
  sources:
    - ../shared/data/bags/os1-128-city-3scans.bag     # OS1-128 street, no signal (fallback L)
    - ../shared/data/bags/os0-128-lab-2scans          # OS0-128 lab
    - ../shared/data/ouster/OS-0-32-U1_v2.2.0_1024x10.pcap  # OS0-32, one scan
  holdout: [os1-128-city-3scans.bag]   # the city fold: the whole city recording
  val_fraction: 0.0
  store_dir: checkpoints/stores/colour_loo_real
  simulations: []             # real recordings only: simulated signal follows 1/range^2 at every
                              # range, against the real near field
  spec: lab4-range
  augment:
    gain: [0.6, 1.4]
    gamma: [0.6, 1.6]
    noise: [0.0, 0.05]
    fallback_rate: 0.3        # a third of the crops show reflectivity as L, as the city bag does
  crop: [32, 1024]            # full-width strips; 32 rows: the OS0-32 scans are 32 x 1024
  batch_size: 16
  num_workers: 1
  crops_per_scan: 40
  source_weights: {os0-128-lab-2scans: 3, OS-0-32-U1_v2.2.0_1024x10: 4}
  min_crop_valid: 0.3
