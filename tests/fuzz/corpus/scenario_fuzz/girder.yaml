# A Pratt girder 6 m long and 1.2 m deep, in four panels of 1.5 m, on two
# posts 1.5 m high: verticals at every panel point, diagonals falling from
# the ends toward midspan. The robot starts on the left post and climbs onto
# the girder and along it to the top chord's last panel, crossing a linker
# at every panel point.
name: girder
seed: 6

truss:
  ground: 0.0
  generator:
    type: girder
    pattern: pratt
    span: 6.0
    depth: 1.2
    panels: 4
    elevation: 1.5
    radius_min: 0.022   # verticals, diagonals
    radius_max: 0.030   # chords, posts

robot:
  # a post is vertical, so angle 0 is world +x: at −π/2 the robot stands
  # out of the girder's plane (y = 0) toward −y
  start: {member: post0, s: 0.7, angle: -1.570796, gripper: 1}

goal:
  member: top3
  tolerance: 0.15

sensor:
  trajectory:
    type: orbit
    radius: 4.0
    height: 2.2
    arc_start: -2.356
    arc: 1.571
    frames: 30
  noise:
    model: kinect2
