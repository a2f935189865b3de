# Sidecar of iqaco_map_base_20.txt (format: docs/MAPS.md).
name: iqaco_map_base_20
source: >-
  res/map_base_20.txt of LiDongDong1996/IQACO @ 8067f13eafb98a84bc50d2cbce2490bd89616c84
  (byte-identical copy); D. Li and L. Wang, "Research on Mobile Robot Path Planning Based on
  Improved Q-Evaluation Ant Colony Optimization Algorithm", Eng. Appl. of AI (2025).
licence: MIT, Copyright (c) 2025 Dongdong Li
start: [0.5, 19.5]
goal: [19.5, 0.5]
