# The sensor-rate signal model (issue 15): FastSR with one efficient residual unit ("nano1",
# 740 parameters) on the data, split and schedule of the signal reference's first stage.
# Stack it last (1.5 min on a core), then export it for the sampler:
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml --config configs/sr/fast_nano_x2_signal.yaml \
#       --config configs/sr/fast_nano1_x2_signal.yaml
# shipped as checkpoints/reference/sr-signal-x2-fast.ckpt and its ONNX folder:
#   python train/reference_checkpoint.py checkpoints/sr/fast_nano1_x2_signal_e10/checkpoints/last.ckpt \
#       checkpoints/reference/sr-signal-x2-fast.ckpt --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml --config configs/sr/fast_nano_x2_signal.yaml \
#       --config configs/sr/fast_nano1_x2_signal.yaml
#   lidarenh export checkpoints/reference/sr-signal-x2-fast.ckpt --format onnx \
#       --out checkpoints/reference/sr-signal-x2-fast
# (the same run as fast_nano_x2_signal.yaml with --model.net.init_args.blocks 1, as
# configs/eval/fast_models.yaml's header had it). Never trained on: TIERS images 200-299, BALM
# scans 52-69 and lab-bag scan 1 (sr_signal_reference.yaml's data.holdout).
trainer:
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: fast_nano1_x2_signal_e10
model:
  net:
    class_path: lidarenh.nets.fast_sr.FastSR
    init_args:
      blocks: 1
