# Verification case: two blocks joined by a hinge (axis +Y) with a rotational spring,
# each side attached through a distributing coupling; 100 N down at the tip of B.
# Statics: the hinge carries 100 N and M = 100 N x 50 mm = 5000 N·mm; the spring opens by
# M / k = 5e-4 rad, which adds M / k x 50 mm = 0.025 mm at the tip (compared with a lock).
# Connector frame of axis +Y: local x = +Y, y = +X, z = -Z, so the force on end b is
# [0, 0, -100, -5000, 0, 0] (it holds block B up and against the load's moment).
name: hinge_pair
description: Two TET10 blocks joined by a sprung hinge between distributing couplings.
mesh: {file: hinge_pair.geo, order: 2, size: 5}
parts:
  - {name: A, cells: A, material: steel-s355}
  - {name: B, cells: B, material: steel-s355}
reference_points:
  - {name: ra, at: [50, 5, 5]}
  - {name: rb, at: [50, 5, 5]}
couplings:
  - {name: ca, type: distributing, reference: ra, nodes: a_end}
  - {name: cb, type: distributing, reference: rb, nodes: b_start, weighting: area}
connectors:
  - {name: J, type: hinge, a: ra, b: rb, axis: [0, 1, 0], stiffness: {rx: 1.0e7}}
supports:
  - {name: root, nodes: root, fix: [ux, uy, uz]}
loads:
  - {name: tip load, type: force, nodes: tip, total: [0, 0, -100]}
output: {tip: tip, images: false}
