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
workspace:
  grid: {x: [0, 300], y: [-500, 500], z: [-350, 0], step: 2}   # paper section 4: 13,314,576 points
  # Required surgical volume: the paper's (ref. 22, measured at UMF "Iuliu Hatieganu") is not
  # available. Assumption: a 100 mm diameter cylinder on the nominal instrument axis,
  # 100-200 mm deep from the RCM (pancreas head/body region below an upper-abdominal port).
  required_volume: {type: cylinder, axis: [0.5, 0, -0.8660254], radius: 50, depth: [100, 200]}
  singularity_threshold: 100   # cond(dq/dE) above this counts as near-singular; assumption
