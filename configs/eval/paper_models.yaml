# The big run with SR + colorization checkpoints (every combination the channels allow):
#   python eval/odometry.py --config configs/eval/paper.yaml --config configs/eval/paper_models.yaml
# CPU inference of SR (2x) + colorization costs ~12 s per 128 x 1024 frame on one core, so the
# simulated sequences are cut to 30 scans here; paper.yaml alone runs all 120 without models.
recordings:
  - {path: outputs/sim/hall, name: hall, max_scans: 30}
  - {path: outputs/sim/corridor, name: corridor, max_scans: 30}
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city}
  - {path: ../shared/data/spinning/hilti, name: hilti}
  - {path: ../shared/data/spinning/nuscenes, name: nuscenes}
out: results/odometry/paper_models
models:
  - name: carn+deoldify
    sr: [checkpoints/downstream/sr_range.ckpt, checkpoints/downstream/sr_signal.ckpt]
    colorizer: checkpoints/downstream/colorize.ckpt
