# Published numbers of the seed papers, shown by `semgrasp report` as reference rows beside
# (never mixed with) our own. Each value is copied exactly from the paper's text; rates and
# accuracies are written as fractions (the paper's 82.41 % is 0.8241), times in the unit of
# the field name. `source` names the paper and table, `hardware` and `data` what the paper
# says they ran on ("not stated" where it says nothing).
#
# Papers (../shared/seeds/ in the project workspace):
#   main:    improved DeepLabV3+ + viewpoint adjustment + DeepLabV3+-GRCNN (000_…)
#   yolo_gg: Sun et al., "Object Recognition and Grasping for Collaborative Robots Based on
#            Vision", Sensors 2024, 24, 195 (YOLO–GG) (001_…)
#   rem:     the rotation-ensemble module (REM) grasp detector (002_…)

papers:
  main: "improved DeepLabV3+ / DeepLabV3+-GRCNN paper"
  yolo_gg: "YOLO–GG (Sun et al., Sensors 2024, 24, 195)"
  rem: "REM rotation-ensemble grasp detector"

segmentation:
  - {method: "Improved DeepLabV3+", data: "VOC2012", miou: 0.8241, mpa: 0.8909, fps: 30.32,
     source: "main, Table I", hardware: "NVIDIA GeForce RTX 3060 GPU, AMD Ryzen 7 5700X CPU"}
  - {method: "Improved DeepLabV3+", data: "the authors' own dataset (LabelMe → VOC, not public)",
     miou: 0.9413, mpa: 0.9708, fps: 38.13,
     source: "main, Table I", hardware: "NVIDIA GeForce RTX 3060 GPU, AMD Ryzen 7 5700X CPU"}
  - {method: "DeepLabV3+", data: "VOC2012", miou: 0.8114, mpa: 0.8912, fps: 12.90,
     source: "main, Table I", hardware: "NVIDIA GeForce RTX 3060 GPU, AMD Ryzen 7 5700X CPU"}
  - {method: "DeepLabV3+", data: "the authors' own dataset (LabelMe → VOC, not public)",
     miou: 0.9355, mpa: 0.9643, fps: 19.10,
     source: "main, Table I", hardware: "NVIDIA GeForce RTX 3060 GPU, AMD Ryzen 7 5700X CPU"}

grasp:
  - {method: "Liu et al. [19]", data: Cornell, iw: 0.952, source: "main, Table II (from the cited paper)", hardware: "not stated"}
  - {method: "Cheng et al. [16]", data: Cornell, iw: 0.954, source: "main, Table II (from the cited paper)", hardware: "not stated"}
  - {method: "Dong et al. [29]", data: Cornell, iw: 0.964, ow: 0.965, source: "main, Table II (from the cited paper)", hardware: "not stated"}
  - {method: "Xu et al. [41]", data: Cornell, iw: 0.969, ow: 0.957, source: "main, Table II (from the cited paper)", hardware: "not stated"}
  - {method: "Kumra et al. [15] (GR-ConvNet)", data: Cornell, iw: 0.977, ow: 0.966, source: "main, Table II (from the cited paper)", hardware: "not stated"}
  - {method: "Dong et al. [42]", data: Cornell, iw: 0.981, source: "main, Table II (from the cited paper)", hardware: "not stated"}
  - {method: "Wang et al. [43]", data: Cornell, iw: 0.979, ow: 0.967, source: "main, Table II (from the cited paper)", hardware: "not stated"}
  - {method: "Zhang et al. [44]", data: Cornell, iw: 0.983, ow: 0.969, source: "main, Table II (from the cited paper)", hardware: "not stated"}
  - {method: "Improved DeepLabV3+-GRCNN", data: Cornell, iw: 0.983, ow: 0.975, source: "main, Table II",
     hardware: "NVIDIA GeForce RTX 3060 GPU, AMD Ryzen 7 5700X CPU"}
  - {method: "REM", data: Cornell, iw: 0.992, ow: 0.986, source: "rem, introduction (“up to”, 25 % IoU)",
     hardware: "not stated"}

task_grasp:
  - {method: "Kuleck et al. [27]", protocol: "real robot, densely cluttered scenes", trials: 100, success_rate: 0.78, detection_s: 0.14,
     source: "main, Table III", hardware: "not stated"}
  - {method: "SSD-GRCNN", protocol: "real robot, densely cluttered scenes", trials: 100, success_rate: 0.82, detection_s: 0.14,
     source: "main, Table III", hardware: "not stated"}
  - {method: "Dong et al. [30]", protocol: "real robot, densely cluttered scenes", trials: 100, success_rate: 0.82,
     source: "main, Table III", hardware: "not stated"}
  - {method: "Li et al. [26]", protocol: "real robot, densely cluttered scenes", trials: 100, success_rate: 0.86, detection_s: 0.11,
     source: "main, Table III", hardware: "not stated"}
  - {method: "Improved DeepLabV3+-GRCNN", protocol: "real robot, densely cluttered scenes", trials: 100, success_rate: 0.91, detection_s: 0.13,
     source: "main, Table III", hardware: "Mitsubishi arm on a mobile base, RealSense D435i; RTX 3060"}
  - {method: "Improved DeepLabV3+-GRCNN", protocol: "real robot, stacked scenes", trials: 100, success_rate: 0.80,
     source: "main, section IV-E text", hardware: "Mitsubishi arm on a mobile base, RealSense D435i; RTX 3060"}

detection:
  - {method: "YOLO–GG", data: "NEU-COCO (self-built)", map50: 0.7832, misdetections: 2, omissions: 4, detection_ms: 28,
     source: "yolo_gg, Tables 1 and 3", hardware: "not stated (robot host: i7-11700H CPU)",
     note: "mAP as the paper's Table 3 gives it (its IoU threshold is not stated); misdetections and omissions over 100 test images"}
  - {method: "YOLOv3", data: "NEU-COCO (self-built)", map50: 0.7450, misdetections: 4, omissions: 6, detection_ms: 32,
     source: "yolo_gg, Tables 1 and 3", hardware: "not stated (robot host: i7-11700H CPU)",
     note: "mAP IoU threshold not stated"}
  - {method: "ConvMixer", data: "NEU-COCO (self-built)", misdetections: 12, omissions: 13, detection_ms: 29,
     source: "yolo_gg, Table 1", hardware: "not stated (robot host: i7-11700H CPU)",
     note: "the text extraction runs the cells together (\"121329 ms\"); read as 12, 13, 29 ms"}
  - {method: "Resnet50", data: "NEU-COCO (self-built)", misdetections: 3, omissions: 5, detection_ms: 82,
     source: "yolo_gg, Table 1", hardware: "not stated (robot host: i7-11700H CPU)",
     note: "the text extraction runs the cells together (\"3582 ms\"); read as 3, 5, 82 ms"}
  - {method: "Faster R-CNN", data: "NEU-COCO (self-built)", map50: 0.7110, source: "yolo_gg, Table 3", hardware: "not stated", note: "mAP IoU threshold not stated"}
  - {method: "YOLOv5L", data: "NEU-COCO (self-built)", map50: 0.7680, source: "yolo_gg, Table 3", hardware: "not stated", note: "mAP IoU threshold not stated"}
  - {method: "DCC-CenterNet", data: "NEU-COCO (self-built)", map50: 0.7940, source: "yolo_gg, Table 3", hardware: "not stated", note: "mAP IoU threshold not stated"}
  - {method: "RDD-YOLO", data: "NEU-COCO (self-built)", map50: 0.8110, source: "yolo_gg, Table 3", hardware: "not stated", note: "mAP IoU threshold not stated"}

objects:
  - {objects: 2, recognition_accuracy: 0.96, recognition_ms: 24, grasp_accuracy: 0.94,
     source: "yolo_gg, Table 4", hardware: "KINOVA 6-DOF arm, RealSense D435i, i7-11700H host",
     note: "100 experiments per object count on the real robot; grasp accuracy is its capture accuracy"}
  - {objects: 3, recognition_accuracy: 0.95, recognition_ms: 27, grasp_accuracy: 0.93,
     source: "yolo_gg, Table 4", hardware: "KINOVA 6-DOF arm, RealSense D435i, i7-11700H host",
     note: "100 experiments per object count on the real robot; grasp accuracy is its capture accuracy"}
  - {objects: 4, recognition_accuracy: 0.91, recognition_ms: 33, grasp_accuracy: 0.90,
     source: "yolo_gg, Table 4", hardware: "KINOVA 6-DOF arm, RealSense D435i, i7-11700H host",
     note: "100 experiments per object count on the real robot; grasp accuracy is its capture accuracy"}

# The main paper shows the viewpoint adjustment in figures only (Fig. 8 in Webots, Fig. 9 on
# the robot, "an average FPS of approximately 39"): no success rate, steps or time to copy.
viewpoint: []
