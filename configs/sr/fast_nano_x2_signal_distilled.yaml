# FastSR "nano" x2 on signal distilled from the reference signal model (issue 15): stacked after
# sr_signal_reference.yaml and fast_nano_x2_signal.yaml, the same data, split and schedule, the
# pixel loss half on the ground truth and half on the reference model's output
# (lidarenh.training.distill). The reference model trained on the same split, so the held-out
# scans stay unseen by both.
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/sr_signal_reference.yaml --config configs/sr/fast_nano_x2_signal.yaml \
#       --config configs/sr/fast_nano_x2_signal_distilled.yaml --model.net.init_args.blocks 1 \
#       --trainer.logger.init_args.version fast_nano1_x2_signal_distilled_w0.5
# (teacher_weight 0.5 was chosen over 1.0 on configs/eval/fast_models_validation.yaml; the
# teacher's forward passes make it ~9 CPU minutes instead of 1.5: the run README reports
# stopped at step 966 of 999 under fast_nano_x2_signal.yaml's max_time)
model:
  teacher: checkpoints/reference/sr-signal-x2.ckpt
  teacher_weight: 0.5
