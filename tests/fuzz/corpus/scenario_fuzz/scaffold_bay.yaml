# One bay of construction scaffolding, 2 m x 1 m, two lifts of 1.5 m: four
# standards, ledgers and transoms at each lift, one diagonal brace across the
# first lift of the front (-y) face. The robot starts on the front-left
# standard and climbs to the back ledger of the top lift.
name: scaffold_bay
seed: 4

truss:
  ground: 0.0
  generator:
    type: scaffold_bay
    bay_length: 2.0
    bay_width: 1.0
    lift_height: 1.5
    lifts: 2
    radius_min: 0.022   # ledgers, transoms, brace
    radius_max: 0.030   # standards

robot:
  # a standard is vertical, so angle 0 is world +x and π/2 is +y. At 3π/4
  # the robot stands out of the bay's front-left corner, between the left
  # face and the back. It used to start at π, normal to the left face: the
  # I-T-T-T-I chain keeps both grasp axes in one plane, so every step from
  # there lands on the left face normal to it again, and the back ledger
  # needs the first T joint beyond its limit. A plan existed only through
  # the 2.65 µrad by which 3.14159 misses π, turned into 30° by 37 steps of
  # near-singular transfers.
  start: {member: standard0_0, s: 0.7, angle: 2.356194, gripper: 1}

goal:
  member: ledger1_1
  tolerance: 0.15

sensor:
  trajectory:
    type: orbit
    radius: 2.8
    height: 1.8
    arc_start: -2.356
    arc: 1.571
    frames: 30
  noise:
    model: kinect2
