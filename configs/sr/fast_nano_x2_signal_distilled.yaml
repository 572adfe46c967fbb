# FastSR "nano" x2 on signal distilled from the reference signal model (issue 15): stacked after
# sr_signal_reference.yaml and fast_nano_x2_signal.yaml, the same data, split and schedule, the
# pixel loss half on the ground truth and half on the reference model's output
# (lidarenh.training.distill). The reference model trained on the same split, so the held-out
# scans stay unseen by both.
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml --config configs/sr/fast_nano_x2_signal.yaml \
#       --config configs/sr/fast_nano_x2_signal_distilled.yaml --model.net.init_args.blocks 1 \
#       --trainer.logger.init_args.version fast_nano1_x2_signal_distilled
model:
  teacher: checkpoints/reference/sr-signal-x2.ckpt
  teacher_weight: 0.5
