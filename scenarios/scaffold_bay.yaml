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
  # a standard is vertical, so angle 0 is world +x (into the front face,
  # where the brace runs); angle π points the robot out of the bay along -x
  start: {member: standard0_0, s: 0.7, angle: 3.14159, gripper: 1}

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
