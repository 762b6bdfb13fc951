# A narrow 25-35 mm PSD for the reduced tilt-box rig (half width, 0.1 m
# compartments): the CI test test/study/test_tilt_box.cpp and quick
# parameter studies (scripts/tilt_box_study --psd config/psd/narrow_25_35mm.yaml
# --rig-inside 0.36 --rig-height 0.1). NOT the study's material: it keeps a
# small rig ~12 particles wide, where the study's curve scaled coarsely
# (x 0.25, 175 mm boulders) jams it.
format: berm_sim_psd/1
name: narrow_25_35mm
density: 2600.0
points:
  - [0.025, 0.000]
  - [0.035, 1.000]
