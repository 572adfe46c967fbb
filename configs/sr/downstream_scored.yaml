# SR training scored by odometry while it trains: stack after a range SR config, e.g.
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/carn_x2_range.yaml --config configs/sr/carn_x2_range_downstream.yaml \
#       --config configs/sr/downstream_scored.yaml
# Every 5th validation epoch, DownstreamScore (lidarenh/training/downstream.py) runs Algorithm 1
# with the network being trained on the real city bag (3 scans, mocap poses; held out of
# training by carn_x2_range_downstream.yaml) and logs downstream/ape_trans_rmse,
# ape_trans_mean, ape_rot_mean, rpe_trans_rmse, points_per_frame and repeatability. The extra
# ModelCheckpoint keeps the checkpoint best for odometry; `lidarenh export` of it writes the
# score into model.json's `downstream` field. The range model is scored on the combination of
# native and super-resolved range keypoints (rng, rng_2r), the one a range model makes.
trainer:
  callbacks+:
    - class_path: lidarenh.training.downstream.DownstreamScore
      init_args:
        recording: ../shared/data/bags/os1-128-city-3scans.bag
        every_n_epochs: 5
        combos: {rng_rng2r: [rng, rng_2r]}
        sampling: {detector: orb, max_keypoints: 500, signal_channel: reflectivity}
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint   # the best by odometry
      init_args:
        monitor: downstream/ape_trans_rmse
        mode: min
        save_top_k: 1
        filename: "best-downstream-epoch{epoch:03d}-ape{downstream/ape_trans_rmse:.3f}"
        auto_insert_metric_name: false
