format: berm_sim_materials/1
materials: [rock, terrain]
pairs:
  - {a: rock, b: rock, elasticity: 1.0e+10, poisson: 0.25, restitution: 0.3, friction: 0.5, rolling: 0.2, law: hertz}
  - {a: terrain, b: rock, elasticity: 1.0e+10, restitution: 0.0, friction: 0.8, law: linear, damping_time_s: 0.002}
