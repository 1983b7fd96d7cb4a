# ATHENA-1 (paper: Pisla et al., "Design analysis of an innovative parallel robot for
# minimally invasive pancreatic surgery", section 2 eqs. 1-5 and section 4).
# The numeric link lengths are in the paper's refs. 22-23, which are NOT available:
# every length below is an ENGINEERING ASSUMPTION sized by the rule in its comment
# (docs/kinematics.md, "Parameters"). They were not tuned to the paper's counts.
# Units: mm and degrees. Frame: RCM frame (origin at the Remote Centre of Motion).
name: athena1
architecture: athena1
kinematics:
  l: 450          # instrument length; assumption: long laparoscopic instrument (330-450 mm class)
  l1: 370         # carriage-to-apex links; assumption: l_ins 50 -> 250 mm at theta 30 deg spans s = 0.9 l1 -> 0.2 l1
  l3: 370         # carriage-to-slider links; assumption: equal to l1 (same part, slider offset = apex radius)
  l4: 200         # apex-to-P link; assumption
  l5: 70          # piston rod-end link of eq. (3); assumption
  l01: -100       # rail axis X; assumption: rail vertically above P at the nominal pose (psi 180, theta 30, l_ins 250)
  l02: -370       # carriage Y origin; assumption: -l1, centres Y_P = 0 at mid carriage travel (s = l1/2)
  l03: 736        # rail axis Z; assumption: R = l4 + h(s = 0.2 l1) at the nominal pose -> 173.2 + 562.5
  l2min: 125      # piston closed-length term / lower stroke limit (paper section 4: q3 > l2min); assumption
  l2max: 375      # upper stroke limit (paper section 4: q3 < l2max); assumption: 250 mm stroke
  l_ins_max: 250  # paper section 4: l_ins < 250 mm
  slider_reading: symmetric   # eqs. (1)-(2) read as (q1+q2)/2, (q2-q1)/2 like eq. (10); see docs/kinematics.md
pose:             # FEM configuration: instrument fully inserted (paper section 3), nominal direction
  psi: 180        # deg; tip towards +X, the side of the section-4 grid (X in [0, 300])
  theta: 30       # deg; the nominal direction used to size l01, l03
  phi: 0          # deg; tip rotation q4 (does not move the structure)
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
    cylinder:     # q3 piston housing: aluminium tube 40 x 4
      {section: {type: tube, outer_diameter: 40, wall: 4}, material: aluminium-6061-t6}
    rod:          # q3 push rod: stainless bar d 16
      {section: {type: circle, diameter: 16}, material: stainless-304}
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
    convergence_study: ../reports/reference/athena1-convergence/results.json  # its levels: 1.19, 1 (this), 0.84, 0.71
workspace:
  grid: {x: [0, 300], y: [-500, 500], z: [-350, 0], step: 2}   # paper section 4: 13,314,576 points
  # Required surgical volume: the paper's (ref. 22, measured at UMF "Iuliu Hatieganu") is not
  # available. Assumption: a 100 mm diameter cylinder on the nominal instrument axis,
  # 100-200 mm deep from the RCM (pancreas head/body region below an upper-abdominal port).
  required_volume: {type: cylinder, axis: [0.5, 0, -0.8660254], radius: 50, depth: [100, 200]}
  singularity_threshold: 100   # cond(dq/dE) above this counts as near-singular; assumption
