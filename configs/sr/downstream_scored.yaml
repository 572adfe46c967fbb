# SR training scored by the downstream judge while it trains: stack after a range SR config, e.g.
#   python train/sr.py fit --config configs/trainer/default.yaml \
#       --config configs/sr/carn_x2_range.yaml --config configs/sr/downstream_scored.yaml
# Every 5th validation epoch, DownstreamScore (lidarenh/training/downstream.py) runs Algorithm 1
# with the network being trained on BALM scans 0-29 (real OS0-64, ground-truth poses; no range
# training config reads BALM) with the equal-budget fps partner and block-bootstrap intervals,
# and logs downstream/* (docs/training.md). The second ModelCheckpoint keeps the checkpoint the
# judge chose: a later one replaces it only when their paired APE interval lies below 0. These
# scans choose the checkpoint, so a report measures on other scans (e.g. BALM 52-69). The range
# model is scored on the combination of native and super-resolved range keypoints (rng, rng_2r).
trainer:
  callbacks+:
    - class_path: lidarenh.training.downstream.DownstreamScore
      init_args:
        recording: ../shared/data/real/balm-os0-64-70scans
        max_scans: 30
        every_n_epochs: 5
        combos: {rng_rng2r: [rng, rng_2r]}
        sampling: {detector: orb, max_keypoints: 500, signal_channel: signal}
        equal_budget: fps
        select: judge
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint   # the judge's choice
      init_args:
        monitor: downstream/selections
        mode: max
        save_top_k: 1
        filename: "best-downstream-epoch{epoch:03d}-ape{downstream/ape_trans_rmse:.3f}"
        auto_insert_metric_name: false
