# ATHENA-1: link wall thickness against tip stiffness and mass (beam fidelity, ~0.1 s a
# variant).  python -m fem.sweep examples/wall_sweep.yaml
case: ../cases/athena1.yaml
set: {structure.fidelity: beam, structure.solver.method: auto}
grid:
  structure.bodies.l1.section.wall: [1.5, 2, 3, 4, 6]
  structure.bodies.l4.section.wall: [2, 4, 6]
outputs:
  - stiffness_force_only_N_per_mm
  - tip_stiffness.lateral_N_per_mm.0
  - total_mass_kg
stresses: false
