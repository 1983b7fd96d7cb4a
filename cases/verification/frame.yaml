# Verification case: L-shaped space frame of a steel tube (D 20, t 2), fixed at the base,
# 100 N downward at the free corner.  Hand calculation (tests/test_structural_models.py):
#   δ = P (a³ + b³) / (3 E I) + P b² a / (G J) + P (a + b) / (G A_v)
#   (bending of both members, torsion P·b of member 1 turning member 2, shear).
name: frame
description: L-shaped tube frame under a corner load, against the hand calculation.
mesh: {file: frame.geo, order: 1, size: 25}
parts:
  - {name: frame, cells: frame, material: steel-s355,
     section: {type: tube, outer_diameter: 20, wall: 2}, orientation: [0, 0, 1]}
supports:
  - {name: base, nodes: base, fix: [ux, uy, uz, rx, ry, rz]}
loads:
  - {name: corner load, type: force, nodes: tip, total: [0, 0, -100]}
output: {tip: tip, images: false}
