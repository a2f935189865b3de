# Sidecar of winsleo_improved_ant_20x20.txt (format: docs/MAPS.md).
name: winsleo_improved_ant_20x20
source: >-
  The uncommented G=[...] matrix of AntPlan/improved_ant.m in Winsleo/ant_colony_plan @
  82ff954cfeab4e574e248658a42bee8785e349bd (extracted; rows written as 0/1 lines).
licence: Apache-2.0 (Winsleo/ant_colony_plan)
start: [0.5, 19.5]
goal: [19.5, 0.5]
