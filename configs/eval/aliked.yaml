# ALIKE(D) keypoints as in the paper, next to ORB: stack on another eval config, e.g.
#   python eval/odometry.py --config configs/eval/paper.yaml --config configs/eval/aliked.yaml \
#       --out results/odometry/paper_aliked
#   python eval/odometry.py --config configs/eval/quick.yaml --config configs/eval/aliked.yaml
# Every model set is scored once per detector (lidarenh/odometry/detectors.py); the tables and
# the leaderboard name each row's detector (`native [aliked]/comb_0`, `4_7 [aliked]`).
# The paper's settings (its published code): ALIKED with its default score threshold 0.2, at
# most 1500 keypoints per image (per plane of a colour image, as every detector here), tracked
# by mutual nearest neighbour of cosine similarity above 0.8. ORB keeps its Hamming MNN.
# Local weights only (../shared/weights, BSD-3-Clause): nothing is downloaded.
detectors:
  - {}                                        # the base config's sampling (ORB)
  - detector: aliked
    weights: ../shared/weights/aliked-n16.pth
    max_keypoints: 1500
    detection_threshold: 0.2
    min_similarity: 0.8
