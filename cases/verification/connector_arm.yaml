# Verification case: one connector between a grounded reference point `ground` (all six
# DOFs fixed) and the first node of a steel beam arm (gmsh physical point `arm_start`),
# loaded at the arm tip.  This file is the universal joint; tests/test_case_models.py
# runs every other type with --set connectors.0.type=... and connectors.0.stiffness=...
# Connector frame for axis +Z (docs/joints.md): local x = +Z, y = +X, z = +Y (axis_b = +X
# gives the same y for the universal joint).
# Loads at the tip (100, 0, 0): F = (100, 50, -80) N, M = (2000, -3000, 1500) N·mm, i.e.
# at the connector (origin) F and M + r × F = (2000, 5000, 6500) N·mm; in the local frame
#   F_loc = (-80, 100, 50) N,  M_loc = (6500, 2000, 5000) N·mm.
# Ground is rigid, so each spring deflects Δ_i = F_loc,i / k_i exactly (here
#   Δrx = 6500/1e6 = 6.5e-3 rad, Δry = 2000/2e6 = 1e-3 rad), locked components do not move,
# and the connector force on the arm is −(F_loc, M_loc).
# Without a spring on a free component the arm is a mechanism: exit 2 naming the joint.
name: connector_arm
description: Sprung connector between ground and a beam arm, against spring statics.
mesh: {file: connector_arm.geo, order: 1, size: 10}
parts:
  - {name: arm, cells: arm, material: steel-s355,
     section: {type: rectangle, width: 10, height: 10}, orientation: [0, 1, 0]}
reference_points:
  - {name: ground, at: [0, 0, 0]}
connectors:
  - {name: J, type: universal, a: ground, b: arm_start, axis: [0, 0, 1], axis_b: [1, 0, 0],
     stiffness: {rx: 1.0e6, ry: 2.0e6}}
supports:
  - {name: ground, reference: ground, fix: [ux, uy, uz, rx, ry, rz]}
loads:
  - {name: tip force, type: force, nodes: tip, total: [100, 50, -80]}
  - {name: tip moment, type: moment, reference: tip, total: [2000, -3000, 1500]}
output: {tip: tip, images: false}
