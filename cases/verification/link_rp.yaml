# Verification case: a TET10 steel link (100 x 10 x 10 mm, root face fixed) whose end face
# is a kinematic coupling (rigid cap) to the reference point `cap` at the face centre.
# Bending (this file): 100 N along -Z at `cap`.  Timoshenko beam, Cowper k (docs/beam.md):
#   δ = P L³/(3 E Iy) + P L/(k G A) = 0.191933 mm,  θy = P L²/(2 E Iy) = 2.857e-3 rad.
# The rigid cap and the fully fixed root both stop the Poisson contraction of the end
# sections, which beam theory assumes free: expect δ up to ~1.5 % below the beam value.
# Torsion (tests override the load to a moment Mx = 1e4 N·mm at `cap`): Saint-Venant
#   θx = T L/(G J),  J = 0.140577 a⁴ (fem.sections.rectangle_torsion, Timoshenko &
#   Goodier §109) → 8.807e-3 rad; the rigid cap and the root stop the warping of the end
#   sections, which stiffens the link slightly.
name: link_rp
description: Solid link with a kinematic-coupling end cap, bending and torsion at the RP.
mesh: {file: link_rp.geo, order: 2, size: 2.5}
parts:
  - {name: link, cells: link, material: steel-s355}
reference_points:
  - {name: cap, at: [100, 5, 5]}
couplings:
  - {name: cap, type: kinematic, reference: cap, nodes: end}
supports:
  - {name: root, nodes: root, fix: [ux, uy, uz]}
loads:
  - {name: tip load, type: force, reference: cap, total: [0, 0, -100]}
output: {tip: cap, images: false}
