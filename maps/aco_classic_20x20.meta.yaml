# Sidecar of aco_classic_20x20.txt (format: docs/MAPS.md).
name: aco_classic_20x20
source: >-
  The 20x20 G=[...] matrix of the widely copied MATLAB ACO robot path-planning demo, extracted
  from weilei001/ACO @ f39626d38eecd9fb4b413e53cbff3149dcc22b98, file 'main' (identical in
  xuedidi/path_planning @ ab93a765af3a6b55a1ac96714418915c4f1abb05). Original author not
  documented. Task of Xiao et al. (2022), Table 1: top-left to bottom-right.
licence: unknown (the source repository has no licence file; original author not documented)
start: [0.5, 19.5]
goal: [19.5, 0.5]
tasks:
  # Table 1 (Section 6.1), the default task.
  table1: {start: [0.5, 19.5], goal: [19.5, 0.5]}
  # Section 6.3.1 (IACO-DWA on a 20x20 map; the article's map is not public, this is a stand-in).
  sec_6_3_1: {start: [1.5, 0.5], goal: [18.5, 18.5]}
