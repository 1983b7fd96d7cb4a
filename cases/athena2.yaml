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
workspace:
  grid: {x: [0, 300], y: [-500, 500], z: [-350, 0], step: 2}   # paper section 4: 13,314,576 points
  # Required surgical volume: same assumption as athena1.yaml (the paper's ref. 22 is not available).
  required_volume: {type: cylinder, axis: [0.5, 0, -0.8660254], radius: 50, depth: [100, 200]}
  singularity_threshold: 100   # cond(dq/dE) above this counts as near-singular; assumption
