# Verification case: Scordelis-Lo roof, the curved-shell benchmark of MacNeal & Harder,
# "A proposed standard set of problems to test finite element accuracy", Finite Elements
# in Analysis and Design 1 (1985) 3-20.  R 25, L 50, t 0.25, E 4.32e8, ν 0, self weight
# 90 per unit area (-Z); ends on rigid diaphragms (uy = uz = 0), long edges free.
# Reference: vertical displacement at the midspan of a free edge 0.3024 (downward).
# Flat DKT/Allman facets converge to it from below (docs/shell.md: -1.17 % on a 16 x 16
# quarter, -0.76 % on 32 x 32); this mesh is the 32 x 32 one.
# Load: 90 x true area of the half roof, R·(80° in rad)·25 = 872.665 → total 78539.8 N
# (the faceted area is 0.02 % smaller; the traction keeps the total).
name: scordelis_lo
description: Scordelis-Lo roof (DKT + Allman flat shells), against MacNeal & Harder 0.3024.
mesh: {file: scordelis_lo.geo, order: 2}
parts:
  - {name: roof, cells: roof, thickness: 0.25,
     material: {name: Scordelis-Lo, E: 4.32e8, nu: 0.0, density: 1.0e-9, yield: 1.0e9}}
supports:
  # rigid end diaphragm: no displacement in its own plane
  - {name: diaphragm, nodes: diaphragm, fix: [uy, uz]}
  # symmetry about the midspan plane x = 0: ux and the in-plane rotations ry, rz vanish
  - {name: midspan symmetry, nodes: midspan, fix: [ux, ry, rz]}
loads:
  - {name: self weight, type: traction, facets: roof, total: [0, 0, -78539.8]}
output: {tip: free_edge_mid, images: false}
