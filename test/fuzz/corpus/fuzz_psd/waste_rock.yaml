# Default particle size distribution of the waste rock (model.md section 2): the
# study's 60-700 mm model curve (Thoeni et al. 2019, Fig. 2a: an in-situ curve
# 0.08-1200 mm, scalped to 60-700 mm for the DEM model). Format: config/psd/README.md.
#
# The published curve's data are not available to this package, so the points below
# are a RECONSTRUCTION from the curve's endpoints and shape, not digitised values:
#   - endpoints: 0 % passing at 60 mm and 100 % passing at 700 mm (the scalping limits);
#   - shape: a Gates-Gaudin-Schuhmann power law F ~ d^n, the usual form of a blasted
#     rock curve over this range, re-normalised between the scalping limits:
#       F(d) = (d^n - 0.06^n) / (0.7^n - 0.06^n),   n = 0.53;
#   - n was tuned so that the number-mean particle volume of this table (as the sampler
#     interpolates it: F linear in log d between points) is 1.40e-3 m^3, the value
#     derived in model.md section 5 from the study's particle count (Tra2 H = 4 m,
#     60 m berm: ~970 m^3 of rock in ~700,000 particles). d50 is about 0.28 m.
#   - diameters: a sieve-like series (R10 steps), F rounded to 3 decimals.
# Regenerate: F = (d**0.53 - 0.06**0.53) / (0.7**0.53 - 0.06**0.53) at the d below.
format: berm_sim_psd/1
name: waste_rock_60_700mm
# Solid density of the rock [kg/m^3]: not stated in the study; 2600 is a typical
# waste rock solid density (model.md section 2).
density: 2600.0
# [diameter_m, cumulative mass fraction passing]
points:
  - [0.060, 0.000]
  - [0.080, 0.062]
  - [0.100, 0.116]
  - [0.125, 0.178]
  - [0.160, 0.255]
  - [0.200, 0.334]
  - [0.250, 0.422]
  - [0.315, 0.526]
  - [0.400, 0.647]
  - [0.500, 0.776]
  - [0.600, 0.892]
  - [0.700, 1.000]
