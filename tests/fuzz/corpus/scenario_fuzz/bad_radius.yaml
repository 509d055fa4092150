truss:
  members:
    - {id: m0, a: [0, 0, 0.5], b: [1.5, 0, 0.5], radius: 0.03}
    - {id: m1, a: [0, 1, 0.5], b: [1.5, 1, 0.5], radius: 0.03}
    - id: m2
      a: [0, 2, 0.5]
      radius: -0.01
      b: [1.5, 2, 0.5]
robot:
  start: {member: m0}
goal:
  point: [1.0, 0, 0.5]
