# The verdict (issue 13): camera-pretrained vs lidar-trained models, ORB and the paper's ALIKED.
#   python eval/odometry.py --config configs/eval/verdict.yaml
# Simulated sequences first (git-ignored outputs/, a few seconds each):
#   lidarenh simulate --scene hall --scans 20 --out outputs/sim/hall20
#   lidarenh simulate --scene corridor --scans 20 --out outputs/sim/corridor20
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
# Scans: BALM 60-69 (its last 10, held out by the reference signal SR model), the city bag's 3,
# hall 20, corridor 20 (simulated). Cost on an idle machine with 2 CPU cores and workers: 2:
# see README "The verdict" (CARN-M ONNX ~1.5 s and ALIKED-n16 ~1.3 s of one core per 2x frame).
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm, first_scan: 60}
  - {path: outputs/sim/hall20, name: hall}
  - {path: outputs/sim/corridor20, name: corridor}
  # the low-bandwidth profile has no signal: reflectivity is the signal image
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city, signal_channel: reflectivity}
out: results/odometry/verdict
combos:
  rng_sig: [rng, sig]
  comb_0: [rng, sig, sig_2r]
  rng_rng2r: [rng, rng_2r]
  rng_sig_sr: [rng, rng_2r, sig, sig_2r]
baselines: [raw, voxel]
prior_work: []
models:
  - {name: native}
  - {name: camera-carn-m, sr: [checkpoints/reference/camera-carn-m-x2]}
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
workers: 2
