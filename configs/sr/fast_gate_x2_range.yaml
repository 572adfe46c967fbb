# The sensor-rate range model of rng_rng2r (issue 15): FastSR with one efficient residual unit
# whose output is a gated choice between nearest and hole-skipping bilinear depths
# (combine: gate, lidarenh.nets.fast_sr; 740 parameters), distilled from the reference range
# model with the teacher weight 0.5 of fast_nano_x2_range_distilled.yaml (fixed before any
# run). Stack it last, after the data, split and schedule of those configs (1.6 min on a core):
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/edge_x2_range_carn.yaml --config configs/sr/fast_nano_x2_range.yaml \
#       --config configs/sr/fast_nano_x2_range_distilled.yaml --config configs/sr/fast_gate_x2_range.yaml
# shipped as checkpoints/reference/sr-range-x2-fast.ckpt and its ONNX folder:
#   python train/reference_checkpoint.py \
#       checkpoints/sr/fast_gate1_x2_range_distilled_w0.5/checkpoints/last.ckpt \
#       checkpoints/reference/sr-range-x2-fast.ckpt --config configs/trainer/default.yaml \
#       --config configs/sr/edge_x2_range_carn.yaml --config configs/sr/fast_nano_x2_range.yaml \
#       --config configs/sr/fast_nano_x2_range_distilled.yaml --config configs/sr/fast_gate_x2_range.yaml
#   lidarenh export checkpoints/reference/sr-range-x2-fast.ckpt --format onnx \
#       --out checkpoints/reference/sr-range-x2-fast
# Chosen among three gate models (one unit; two units; one unit distilled) on validation only:
# configs/eval/fast_range_validation.yaml (BALM 30-39 and 40-49, hall and corridor seed 1),
# where the two-unit and the distilled model came within 15 % of the full model on all four
# sequences, and the distilled one is the faster of the two (README, "At sensor rate").
# Never trained on: os1-128-city-3scans.bag:1 (validation), :2 and os0-128-lab-2scans:1 (test);
# no BALM scan (the range models train on none).
trainer:
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: fast_gate1_x2_range_distilled_w0.5
model:
  net:
    class_path: lidarenh.nets.fast_sr.FastSR
    init_args:
      blocks: 1
      combine: gate
