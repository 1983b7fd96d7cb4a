# ATHENA-2 (paper: Pisla et al., "Design analysis of an innovative parallel robot for
# minimally invasive pancreatic surgery", section 2 eqs. 6-10 and section 4).
# The numeric link lengths are in the paper's refs. 22-23, which are NOT available:
# every length below is an ENGINEERING ASSUMPTION sized by the rule in its comment
# (docs/kinematics.md, "Parameters"). They were not tuned to the paper's counts.
# Shared parameters are identical to cases/athena1.yaml ("all other kinematic chains
# and geometrical parameters remain identical", section 2).
# Units: mm and degrees. Frame: RCM frame (origin at the Remote Centre of Motion).
name: athena2
architecture: athena2
kinematics:
  l: 450          # = athena1.yaml (instrument length; assumption)
  l1: 370         # = athena1.yaml (carriage-to-apex links; assumption)
  l2: 285         # crank and coupler of eq. (8); assumption: 2 l2 = longest ATHENA-1 piston, l2min + l2max + l5 = 570
  l3: 370         # = athena1.yaml (carriage-to-slider links; assumption)
  l4: 200         # = athena1.yaml (apex-to-P link; assumption)
  l01: -100       # = athena1.yaml (rail axis X; assumption)
  l02: -370       # = athena1.yaml (carriage Y origin; assumption)
  l03: 736        # = athena1.yaml (rail axis Z; assumption)
  l0: 100         # eq. (10) centre X = -l0; used only by eq10_reading: printed; assumption: -l01
  l_ins_max: 250  # paper section 4: l_ins < 250 mm
  q3_min: -45     # deg; paper section 4: q3 in [-45, 45] deg
  q3_max: 45      # deg; paper section 4
  slider_reading: symmetric   # eqs. (6)-(7) read as (q1+q2)/2, (q2-q1)/2 like eq. (10); see docs/kinematics.md
  eq10_reading: rail_axis     # eq. (10) centre on the rail axis (l01, l03) of eq. (7); "printed": (-l0, 0)
  crank_branch: up            # assembly mode of eq. (8); "down" cannot meet q3 in [-45, 45] here (0 points)
pose:             # FEM configuration: the same as athena1.yaml (paper section 3: "a similar position")
  psi: 180        # deg
  theta: 30       # deg
  phi: 0          # deg
  l_ins: 249      # mm; at the insertion limit (section 4: l_ins < 250)
structure:        # the structural model (paper section 3); docs/athena-model.md, docs/case-file.md
  fidelity: solid # TET10 solids from gmsh OpenCASCADE (the paper's kind of model); beam: Timoshenko, < 1 s
  # Sections and materials by body role: ENGINEERING ASSUMPTIONS (the paper gives no drawing);
  # nothing here was tuned to Table 1. Materials: materials/library.yaml.
  bodies:
    frame:        # rails and the five-bar's bridge: steel box, clamped at its joints (frame.support)
      {section: {type: hollow_rectangle, width: 60, height: 40, wall: 4}, material: steel-s355}
    carriage:     # lead-screw carriage blocks of q1, q2: solid aluminium 50 x 30
      {section: {type: rectangle, width: 50, height: 30}, material: aluminium-6061-t6}
    slider:       # the slider on the cross-slide (P1R): as the carriages
      {section: {type: rectangle, width: 50, height: 30}, material: aluminium-6061-t6}
    cross_slide:  # the beam between rails P2R, P3R that carries the slider: aluminium box 40 x 40 x 4
      {section: {type: hollow_rectangle, width: 40, height: 40, wall: 4}, material: aluminium-6061-t6}
    l1:           # carriage-to-apex links: machined aluminium box 30 x 20 x 3 for ~370 mm spans
      {section: {type: hollow_rectangle, width: 30, height: 20, wall: 3}, material: aluminium-6061-t6}
    l3:           # carriage-to-slider links: the same part as l1
      {section: {type: hollow_rectangle, width: 30, height: 20, wall: 3}, material: aluminium-6061-t6}
    l4:           # apex-to-P link carrying the instrument holder: heavier box 40 x 30 x 4
      {section: {type: hollow_rectangle, width: 40, height: 30, wall: 4}, material: aluminium-6061-t6}
    crank:        # q3 crank l2: the l1 link's box section
      {section: {type: hollow_rectangle, width: 30, height: 20, wall: 3}, material: aluminium-6061-t6}
    coupler:      # the second l2 link (R3R to R8R): the same part
      {section: {type: hollow_rectangle, width: 30, height: 20, wall: 3}, material: aluminium-6061-t6}
    holder:       # q4 drive housing at P: aluminium tube 30 x 4
      {section: {type: tube, outer_diameter: 30, wall: 4}, material: aluminium-6061-t6}
    instrument:   # laparoscopic instrument shaft: stainless tube 10 x 1 (a common 10 mm instrument)
      {section: {type: tube, outer_diameter: 10, wall: 1}, material: stainless-304}
    rcm_base:     # five-bar base arc: solid aluminium bar 12 (along the arc normal) x 30 (radial)
      {section: {type: rectangle, width: 12, height: 30}, material: aluminium-6061-t6}
    rcm_arm:      # five-bar arms: solid aluminium bar 10 x 20 (RCM five-bars of 100 mm radius)
      {section: {type: rectangle, width: 10, height: 20}, material: aluminium-6061-t6}
  joints: {}      # bearing / drive stiffness per joint, e.g. {q3: {stiffness: {ux: 2.0e4}}}; default rigid (as the paper)
  frame: {support: joints}   # every frame joint clamped: the paper's fixed frame (section 3)
  load: {tip_force: 30, gravity: [0, 0, -9810]}   # paper section 3: 30 N along the instrument, 1 g (Z up: assumption)
  solver: {method: pardiso}   # direct: the estimate of 'auto' (~20 GB at 570k DOFs) overstates the
                              # measured 7.2 GiB peak, and AMG-CG did not converge in 10 min on these models
  mesh: {element_length: 30, joints: lugs}         # beam fidelity: element length, mm; joints at the solid's lugs
  solid:           # TET10 mesh; bores, bosses: docs/case-file.md
    size: 14       # largest TET10 edge, mm: ~355k DOFs a robot
    convergence_study: ../reports/reference/athena2-convergence/results.json  # its levels: 1.19, 1 (this), 0.84, 0.71
workspace:
  grid: {x: [0, 300], y: [-500, 500], z: [-350, 0], step: 2}   # paper section 4: 13,314,576 points
  # Required surgical volume: same assumption as athena1.yaml (the paper's ref. 22 is not available).
  required_volume: {type: cylinder, axis: [0.5, 0, -0.8660254], radius: 50, depth: [100, 200]}
  singularity_threshold: 100   # cond(dq/dE) above this counts as near-singular; assumption
