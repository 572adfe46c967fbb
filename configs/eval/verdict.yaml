# The verdict (issue 13): camera-pretrained vs lidar-trained models, ORB and the paper's ALIKED.
#   python eval/odometry.py --config configs/eval/verdict.yaml
# Simulated sequences first (git-ignored outputs/, a few seconds each):
#   lidarenh simulate --scene hall --scans 12 --out outputs/sim/verdict-hall12
#   lidarenh simulate --scene corridor --scans 12 --out outputs/sim/verdict-corridor12
# Model sets (nothing to train: every model is in the repository or in ../shared/weights):
#   native         no model: rng and sig as the sensor gives them
#   camera-carn-m  CARN-M pretrained on DIV2K camera photos (../shared/weights/carn_m-div2k.pth,
#                  run as the paper did: 8-bit grey image, x2, back), exported to ONNX with
#                  lidarenh export ../shared/weights/carn_m-div2k.pth --format onnx \
#                      --out checkpoints/reference/camera-carn-m-x2
#   lidar-trained  the shipped reference models, trained on lidar images (checkpoints/reference)
# Combinations: rng_sig (native), comb_0 = rng + sig + sig_2r (the camera and lidar signal SR
# models side by side), rng_rng2r and rng_sig_sr (every SR image; lidar-trained only: the
# camera model super-resolves signal only). No colorization: no camera-pretrained colorizer
# exists here, and ALIKED on three colour planes of 2x images would triple the run.
# Scans: BALM 64-69 (6 of the 10 scans the reference signal SR model held out as its test
# scans), the city bag's 3 (the range model trained on its scan 0), hall and corridor 6 each
# (simulated, 10 Hz). Few scans: ALIKED runs on every image of every model set, and a 2x image
# costs ~1.3 s of one core (CARN-M ONNX ~1.5 s per frame); one process per recording
# (workers: 4). Measured on 2 CPU cores: 281 s with nothing else running, 309 s at load
# ~6-7, 870 s (14.5 min) at load ~18-20; tables and answer in README "The verdict".
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm, first_scan: 64}
  - {path: outputs/sim/verdict-hall12, name: hall, max_scans: 6}
  - {path: outputs/sim/verdict-corridor12, name: corridor, max_scans: 6}
  # the low-bandwidth profile has no signal: reflectivity is the signal image
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city, signal_channel: reflectivity}
out: results/odometry/verdict
combos: [rng_sig, comb_0, rng_rng2r, rng_sig_sr]   # built-in (lidarenh/sampling/combos.py)
baselines: [raw, voxel]
prior_work: []
models:
  - {name: native}
  - {name: camera-carn-m, sr: [checkpoints/reference/camera-carn-m-x2]}
  - name: lidar-trained
    sr: [checkpoints/reference/sr-range-x2.ckpt, checkpoints/reference/sr-signal-x2]
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
detectors:
  - {}                                        # ORB, 500 per image plane
  - detector: aliked                          # the paper's settings (configs/eval/aliked.yaml)
    weights: ../shared/weights/aliked-n16.pth
    max_keypoints: 1500
    detection_threshold: 0.2
    min_similarity: 0.8
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 4
