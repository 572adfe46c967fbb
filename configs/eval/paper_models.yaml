# The big run with SR + colorization models (every combination the channels allow):
#   python eval/odometry.py --config configs/eval/paper.yaml --config configs/eval/paper_models.yaml
# The models are `lidarenh export` folders (ONNX, one thread per worker: ~1.9x faster than the
# eager checkpoints on CPU); checkpoint paths (.ckpt) work the same. They come from
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/carn_x2_range.yaml \
#       --config configs/sr/carn_x2_range_downstream.yaml   # never saw city, hilti or nuscenes
#   python train/sr.py fit --config configs/trainer/default.yaml --config configs/sr/carn_x2_signal.yaml
#   python train/colorize.py fit --config configs/trainer/default.yaml --config configs/colorize/deoldify_small.yaml
#   lidarenh export CKPT --format onnx --out checkpoints/exported/NAME
# SR (2x) + colorization of one 128 x 1024 frame costs ~2.7 s on one CPU core, so the whole run
# takes ~12 min with workers: 2.
recordings:
  - {path: outputs/sim/hall, name: hall}
  - {path: outputs/sim/corridor, name: corridor}
  # reflectivity as the signal image: the colorizer saw city scans 0 and 1 (its L there is
  # reflectivity too); the signal SR model was trained on signal, never on reflectivity
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city, signal_channel: reflectivity}
  - {path: ../shared/data/spinning/hilti, name: hilti}
  - {path: ../shared/data/spinning/nuscenes, name: nuscenes}
out: results/odometry/paper_models
models:
  - name: carn+deoldify
    sr: [checkpoints/exported/sr_range_downstream, checkpoints/exported/sr_signal]
    colorizer: checkpoints/exported/colorize_deoldify_small
