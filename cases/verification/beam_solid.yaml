# Verification case: beam-solid mixed model.  The 100 x 10 x 10 mm steel bar of
# cantilever.yaml, modelled as a TET10 block (x = 0..50, root fixed) plus a Timoshenko
# beam arm (x = 50..100, rectangle 10 x 10).  The block's end face is coupled to the
# arm's first node, a gmsh physical point (one node) used as the coupling reference.
# 100 N along -Z at the arm tip.
# Reference: the same bar as one Timoshenko beam, δ = P L³/(3 E I) + P L/(k G A)
#   = 0.191933 mm; the fixed root face (Poisson contraction restrained) and, for the
#   kinematic coupling, the rigid junction face make the mixed model up to ~1.5 % stiffer.
# Statics: reactions (0, 0, 100) N and moment about the origin (500, -10000, 0) N·mm;
#   the arm's root section carries M = 100 N x 50 mm → σ = 6 M/(b h²) = 30 MPa.
# tests/test_case_models.py also runs it with `--set couplings.0.type=distributing`.
name: beam_solid
description: Solid block + beam arm joined by a coupling at the arm's end point.
mesh: {file: beam_solid.geo, order: 2, size: 2.5}
parts:
  - {name: block, cells: block, material: steel-s355}
  - {name: arm, cells: arm, material: steel-s355,
     section: {type: rectangle, width: 10, height: 10}, orientation: [0, 1, 0]}
couplings:
  - {name: junction, type: kinematic, reference: arm_root, nodes: block_end}
supports:
  - {name: root, nodes: root, fix: [ux, uy, uz]}
loads:
  - {name: tip shear, type: force, nodes: tip, total: [0, 0, -100]}
output: {tip: tip, images: false}
