# Verification case: the steel bar of cantilever.yaml (100 x 10 x 10 mm, 100 N tip shear
# along -Z) idealised as a Timoshenko beam (line cells, rectangle section 10 x 10).
# Reference (exact for this element at the nodes, docs/beam.md):
#   δ = P L³/(3 E Iy) + P L/(k G A),  Iy = 10⁴/12 mm⁴, Cowper k = 10(1+ν)/(12+11ν)
#     = 0.190476 + 0.001457 = 0.191933 mm (E 210 GPa, ν 0.3)
#   σ at the root = M c / I = 6 P L/(b h²) = 60 MPa.
# The TET10 solid of cantilever.yaml gives 0.7-0.8 % less: its root face is fixed in all
# three directions, which also stops the Poisson contraction there (a beam root does not).
# tests/test_case_models.py compares both idealisations.
name: bar_beam
description: Beam idealisation of the cantilever bar, against Timoshenko and the TET10 solid.
mesh: {file: bar_beam.geo, order: 1, size: 10}
parts:
  - {name: bar, cells: bar, material: steel-s355,
     section: {type: rectangle, width: 10, height: 10}, orientation: [0, 1, 0]}
supports:
  - {name: root, nodes: root, fix: [ux, uy, uz, rx, ry, rz]}
loads:
  - {name: tip shear, type: force, nodes: tip, total: [0, 0, -100]}
output: {tip: tip, images: false}
