# Verification case: TET10 cantilever block 100 x 10 x 10 mm, steel, 100 N tip shear.
# Reference (Timoshenko beam, shear coefficient of a square, Cowper):
#   δ = P L³ / (3 E I) + P L / (k G A) = 0.1919 mm;  σ_max at the root = 6 P L / (b h²) = 60 MPa
# A fully fixed root restrains the Poisson contraction, which beam theory does not:
# expect δ slightly (< 1 %) below the beam value.
name: cantilever
description: TET10 cantilever block under tip shear, against Timoshenko beam theory.
mesh: {file: cantilever.geo, order: 2, size: 2.5}
parts:
  - {name: beam, cells: beam, material: steel-s355}
supports:
  - {name: root, nodes: root, fix: [ux, uy, uz]}
loads:
  - {name: tip shear, type: force, nodes: tip, total: [0, 0, -100]}
output: {tip: tip}
