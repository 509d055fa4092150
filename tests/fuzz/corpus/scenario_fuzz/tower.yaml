# A square lattice tower, 1.2 m wide and three lifts of 1.4 m: four legs,
# four beams at the top of every lift and one diagonal in every face of every
# lift, reversed from lift to lift (a zigzag up each face). The robot starts
# low on the front-left leg and climbs to the back beam at the top: the way
# up turns the corners, from one face onto the one perpendicular to it.
name: tower
seed: 5

truss:
  ground: 0.0
  generator:
    type: tower
    bay_width: 1.2
    lift_height: 1.4
    lifts: 3
    bracing: alternating
    radius_min: 0.022   # beams, diagonals
    radius_max: 0.030   # legs

robot:
  # a leg is vertical, so angle 0 is world +x and π/2 is +y: at −3π/4 the
  # robot stands out of the front-left corner, away from both faces
  start: {member: leg0_0, s: 0.6, angle: -2.356194, gripper: 1}

goal:
  member: beam2_2
  tolerance: 0.15

sensor:
  trajectory:
    type: orbit
    radius: 3.2
    height: 2.6
    arc_start: -2.356
    arc: 1.571
    frames: 30
  noise:
    model: kinect2
