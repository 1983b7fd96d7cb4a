# Verification case: simply supported square steel plate, a = 100 mm, t = 1 mm, uniform
# load q = 0.01 MPa.  Navier series (Timoshenko & Woinowsky-Krieger, Table 8, ν = 0.3):
#   w_max = 0.00406 q a⁴ / D,  D = E t³ / (12 (1 − ν²))  →  w_max = 0.2126 mm.
# Edges: uz = 0 (soft simple support, rotations free); in-plane DOFs fixed there too,
# which does not change the bending solution of a flat plate (membrane and bending decouple).
name: plate
description: Simply supported square plate under uniform load (DKT shell), against Navier.
mesh: {file: plate.geo, order: 1, size: 5}
parts:
  - {name: plate, cells: plate, material: steel-s355, thickness: 1}
supports:
  - {name: edges, nodes: edges, fix: [ux, uy, uz]}
loads:
  - {name: q, type: traction, facets: plate, total: [0, 0, -100]}
output: {tip: centre, images: false}
