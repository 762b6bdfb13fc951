format: berm_sim_psd/1
name: x
points:
  - [1e-200, 0]
  - [1, 1]
