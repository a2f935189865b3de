# Sidecar of paper_env2_20x20.map (format: docs/MAPS.md).
name: paper_env2_20x20
source: >-
  Made for iacodwa-gym (hand-placed blocks) as a stand-in for environment 2 of Xiao et al.
  (2022), Section 6.2, whose map is not public: eleven obstacle blocks with gaps of at least
  2 cells between them, so that traditional DWA's detour (task 'detour') and its wandering
  near a goal next to an obstacle (task 'goal_near_obstacle', goal cell directly below a
  block) can happen. A one-cell wall from the bottom edge up to the block at x 9-12, y 3-5
  (x 10-11, y 0-3, added for the DWA tests) closes the corridor along the bottom edge:
  without it, traditional DWA's detour along that edge still reached the 'detour' goal.
licence: MIT (iacodwa-gym)
start: [2.5, 0.5]
goal: [17.5, 11.5]
tasks:
  detour: {start: [2.5, 0.5], goal: [17.5, 11.5]}
  goal_near_obstacle: {start: [2.5, 0.5], goal: [9.5, 12.5]}
