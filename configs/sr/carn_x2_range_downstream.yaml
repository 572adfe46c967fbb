# The range SR model for the downstream score (configs/eval/paper_models.yaml): stacked after
# carn_x2_range.yaml, it holds out EVERY scan of the real recordings that eval/odometry.py scores
# (the city bag, hilti, nuscenes) as well as lab scan 1, so no odometry number comes from
# images the network was trained on. It trains on the simulator's road sequence, lab scan 0,
# the OS0-32 pcap and the KITTI clouds:
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/carn_x2_range.yaml --config configs/sr/carn_x2_range_downstream.yaml
trainer:
  max_time: "00:00:45:00"
  logger:
    class_path: lightning.pytorch.loggers.TensorBoardLogger
    init_args:
      save_dir: checkpoints
      name: sr
      version: carn_x2_range_downstream
data:
  holdout: [os1-128-city-3scans.bag, os0-128-lab-2scans:1, hilti, nuscenes]
