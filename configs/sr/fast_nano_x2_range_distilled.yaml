# FastSR "nano" x2 on range distilled from the reference range model (issue 15), the range
# counterpart of fast_nano_x2_signal_distilled.yaml with its teacher weight (0.5, fixed in
# advance: no choice was made on any scan here): stacked after edge_x2_range_carn.yaml and
# fast_nano_x2_range.yaml, the same data, split and schedule, the masked L1 half on the ground
# truth and half on the reference EdgeSR's output (lidarenh.training.distill). The teacher
# trained on the same split, so the held-out scans stay unseen by both.
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/edge_x2_range_carn.yaml --config configs/sr/fast_nano_x2_range.yaml \
#       --config configs/sr/fast_nano_x2_range_distilled.yaml --model.net.init_args.blocks 1 \
#       --trainer.logger.init_args.version fast_nano1_x2_range_distilled_w0.5
# Never trained on: os1-128-city-3scans.bag:1 (validation), :2 and os0-128-lab-2scans:1 (test).
trainer:
  max_time: "00:00:20:00"     # the teacher's forward passes cost more than the student's steps
model:
  teacher: checkpoints/reference/sr-range-x2.ckpt
  teacher_weight: 0.5
