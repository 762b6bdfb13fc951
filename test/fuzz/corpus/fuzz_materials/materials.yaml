# Contact materials (model.md section 2, the study's Tables 6 and 7), read by
# loadMaterials() (berm_sim_assets, include/berm_sim/assets/materials_config.h).
# SI units. Floats are written with a '.' and a signed exponent (1.0e+10) so that
# YAML 1.1 parsers (PyYAML) read them as floats too.
#
# materials: names of the contact materials (ids of MaterialTable, at most 32).
#   rock    waste-rock particles (spheres with rolling resistance)
#   terrain the ground (a rigid plane)
#   tyre    the truck's tyres
#   steel   the truck body/chassis ("truck body" in Table 7)
# pairs: one entry per unordered pair (a, b) = (b, a); keys
#   a, b, elasticity [N/m^2], restitution [-], friction [-], law (hertz|linear),
#   required; poisson [-] (default 0.25, used by the Hertz law only), rolling [-]
#   (default 0.0), damping_time_s [s] (default 0.0 = World::Settings default).
#   law linear: compliance 1/elasticity independent of the contact size.
# A pair of listed materials that is not listed here keeps the core default
# ContactMaterial (see applyMaterials()).
format: berm_sim_materials/1

materials: [rock, terrain, tyre, steel]

pairs:
  # Table 6: particle-particle.
  - {a: rock, b: rock, elasticity: 1.0e+10, poisson: 0.25, restitution: 0.3, friction: 0.5, rolling: 0.2, law: hertz}
  # Table 7: particle-terrain.
  - {a: rock, b: terrain, elasticity: 1.0e+10, poisson: 0.25, restitution: 0.3, friction: 1.0, rolling: 0.5, law: hertz}
  # Table 7: particle-tyre (rolling resistance "-" in the table: none).
  - {a: rock, b: tyre, elasticity: 1.0e+8, poisson: 0.25, restitution: 0.75, friction: 1.0, rolling: 0.0, law: hertz}
  # Table 7: particle-truck body (rolling resistance "-" in the table: none).
  - {a: rock, b: steel, elasticity: 1.0e+8, poisson: 0.25, restitution: 0.75, friction: 1.0, rolling: 0.0, law: hertz}
  # Tyre-terrain (model.md section 2, text below Table 7): a linear compliance,
  # independent of the contact patch area. Same values as terrain_contact in
  # config/truck.yaml, which the truck scene still reads; a run takes the
  # tyres' rolling resistance from there (terrain_contact.rolling_resistance),
  # not from the rolling value here.
  - {a: tyre, b: terrain, elasticity: 1.0e+10, restitution: 0.0, friction: 0.8, rolling: 0.0, law: linear}
  # Steel-terrain (chassis/body scraping the ground): NOT from the study; the
  # values the truck scene uses (src/study/truck_scene.cpp: tyre-terrain with
  # friction 0.5).
  - {a: steel, b: terrain, elasticity: 1.0e+10, restitution: 0.0, friction: 0.5, rolling: 0.0, law: linear}
