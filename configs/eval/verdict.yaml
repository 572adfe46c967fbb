# The verdict: native images vs camera-pretrained vs lidar-trained SR models, judged at equal
# point budgets with paired block-bootstrap intervals (docs/evaluation.md).
#   lidarenh simulate --scene hall --scans 40 --out outputs/sim/judge-hall40
#   lidarenh simulate --scene corridor --scans 40 --out outputs/sim/judge-corridor40
#   python eval/odometry.py --config configs/eval/verdict.yaml
# Model sets (nothing to train: every model is in the repository):
#   native         no model: rng and sig as the sensor gives them
#   camera-carn-m  CARN-M pretrained on DIV2K camera photos, run as the paper did (8-bit grey
#                  image, x2, back), exported from ../shared/weights/carn_m-div2k.pth
#   lidar-trained  the shipped reference SR models, trained on lidar images
# Scans the models saw: the lidar-trained signal model trained on BALM 0-51 (52-57 chose its
# settings, 60-69 are its test scans) and the range model on the city bag's scan 0; neither
# saw the simulated hall or corridor. balm-0-69 is the whole real sequence with signal, so
# its lidar-trained rows include the signal model's training scans; balm-52-69 is the part it
# never trained on. The city bag's 3 scans are too short to rank anything (the tables say so).
# ORB only: ALIKED costs ~1.3 s of one core per 2x image, too slow for 170 scans on 2 cores.
recordings:
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm-0-69}
  - {path: ../shared/data/real/balm-os0-64-70scans, name: balm-52-69, first_scan: 52}
  - {path: outputs/sim/judge-hall40, name: hall}
  - {path: outputs/sim/judge-corridor40, name: corridor}
  # the low-bandwidth profile has no signal: reflectivity is the signal image
  - {path: ../shared/data/bags/os1-128-city-3scans.bag, name: city, signal_channel: reflectivity}
out: results/odometry/verdict
combos: [rng_sig, comb_0, rng_rng2r, rng_sig_sr]   # built-in (lidarenh/sampling/combos.py)
baselines: [raw, voxel]
prior_work: []
equal_budget: [voxel, random, fps]
budgets: [100, 200, 400, 800, 1600, 3200, 6400]
bootstrap: {block: 10, draws: 1000, seed: 0, level: 0.95, min_frames: 10}
models:
  - {name: native}
  - {name: camera-carn-m, sr: [checkpoints/reference/camera-carn-m-x2]}
  - name: lidar-trained
    sr: [checkpoints/reference/sr-range-x2.ckpt, checkpoints/reference/sr-signal-x2]
sampling:
  detector: orb
  max_keypoints: 500
  signal_channel: signal
odometry:
  max_range: 100.0
  deskew: true
  threads: 1
workers: 2
