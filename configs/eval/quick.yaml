# A one-minute smoke run on the real city recording (pcap + KITTI reference poses):
#   python eval/odometry.py --config configs/eval/quick.yaml
recordings:
  - {path: ../shared/data/ouster/OS-1-128_v2.3.0_1024x10_lb_n3.pcap, name: city}
out: results/odometry/quick
prior_work: ["4_7"]
sampling: {detector: orb, max_keypoints: 500, signal_channel: reflectivity}
