# The reference x2 range model (checkpoints/reference/sr-range-x2.ckpt, this run's last.ckpt
# stripped by train/reference_checkpoint.py): configs/sr/edge_x2_range.yaml's convex EdgeSR
# (its last.ckpt, weights only) fine-tuned with the planar candidate on (EdgeSR plane=True: a
# plane fitted in inverse range over the window's returns on the centre's surface, so a new
# ray follows a slanted surface and extends it half a pixel past its last return). The head
# keeps its shape: the new logit is the convex model's unused (zero) residual channel, so the
# fine-tune starts at the convex model plus a 30 % share for the new candidate.
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/edge_x2_range.yaml
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/edge_x2_range.yaml \
#       --config configs/sr/edge_x2_range_plane.yaml
# Validation inside the run is off: the choices were made with eval/sr_quality.py on the
# validation scan city 1 only. Scans never trained on (restated: data.holdout):
#   os1-128-city-3scans.bag:1  validation scan
#   os1-128-city-3scans.bag:2  test scan (README table)
#   os0-128-lab-2scans:1       test scan (README table)
trainer:
  max_epochs: 6
  max_time: "00:00:12:00"
  check_val_every_n_epoch: 1
  limit_val_batches: 0
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: edge_x2_range_plane
model:
  init_from: checkpoints/sr/edge_x2_range/checkpoints/last.ckpt
  net:
    class_path: lidarenh.nets.edge_sr.EdgeSR
    init_args:
      features: 32
      window: [3, 3]
      residual: 0.0
      degradation: area
      plane: true
      plane_tolerance: 0.1    # validation scan, the candidate alone: MAE 0.299 / 0.276 / 0.277 /
                              # 0.293 m at 5 / 10 / 20 / 40 % (nearest 0.602)
      plane_prior: 0.3        # validation scan after this fine-tune: MAE 0.3324 m, flying 12.5 %
                              # (0.05: 0.3337 m, 12.6 %; 12 epochs instead of 6: 0.3322 m)
  optimizer:
    class_path: torch.optim.AdamW
    init_args:
      lr: 0.0005
      weight_decay: 0.0001
  scheduler:
    class_path: torch.optim.lr_scheduler.CosineAnnealingLR
    init_args:
      T_max: 6                # = trainer.max_epochs
data:
  holdout: [os1-128-city-3scans.bag:1, os1-128-city-3scans.bag:2, os0-128-lab-2scans:1]
