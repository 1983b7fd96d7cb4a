# Verification case: shell-solid mixed model.  A TET10 block 20 x 40 x 10 mm (root face
# fixed) carries a DKT shell plate 100 x 40 x 2 mm in its mid-plane.  Both the block's end
# face and the plate's root edge are kinematically coupled to the reference point `joint`
# (so the plate is clamped into the block); the plate's tip edge is coupled to `tip`,
# where 10 N acts along -Z.  ν = 0 (inline material) makes the plate a beam exactly
# (no anticlastic curvature, no Poisson restraint at the fixed root).
# Reference, hand calculation (tests/test_case_models.py): plate as Euler-Bernoulli strip
#   P L³/(3 E I_p), I_p = 40·2³/12, plus the block as a Timoshenko cantilever under the
#   shear P and the moment P L at its end: w_b + θ_b L.
#   = 0.595238 + 0.003472 mm = 0.598710 mm (block ≈ 0.6 % of the total).
# Statics: reactions (0, 0, 10) N, moment about the origin (200, -1200, 0) N·mm.
name: shell_solid
description: Solid block + shell plate joined through a reference point, against hand statics.
mesh: {file: shell_solid.geo, order: 2, size: 5}
parts:
  - {name: block, cells: block, material: &nu0 {name: steel nu=0, E: 210000, nu: 0.0,
                                                density: 7.85e-9, yield: 355}}
  - {name: plate, cells: plate, material: *nu0, thickness: 2}
reference_points:
  - {name: joint, at: [20, 20, 5]}
  - {name: tip, at: [120, 20, 5]}
couplings:
  - {name: block face, type: kinematic, reference: joint, nodes: block_end}
  - {name: plate root, type: kinematic, reference: joint, nodes: plate_root}
  - {name: plate tip, type: kinematic, reference: tip, nodes: plate_tip}
supports:
  - {name: root, nodes: root, fix: [ux, uy, uz]}
loads:
  - {name: tip load, type: force, reference: tip, total: [0, 0, -10]}
output: {tip: tip, images: false}
