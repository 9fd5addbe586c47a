# A serial arm: revolute, prismatic, revolute, with springs in the first two
# (review of issue 6: a point on link1 is held in 5 directions; angles
# beyond 90° and 180°).
name: serial RPR
materials: {steel: {E: 210e9, nu: 0.3}}
sections: {s: {shape: rectangle, width: 0.03, height: 0.02}}
bodies:
  ground: {type: ground, points: {O: [0,0,0]}}
  link1:
    type: flexible
    points: {O: [0,0,0], A: [0.4,0,0]}
    beams: [{between: [O, A], section: s, material: steel, z_axis: [0,0,1], elements: 2}]
  link2:
    type: flexible
    points: {A: [0.4,0,0], B: [0.7,0,0]}
    beams: [{between: [A, B], section: s, material: steel, z_axis: [0,0,1]}]
  link3:
    type: flexible
    points: {B: [0.7,0,0], T: [0.7,0.2,0.05]}
    beams: [{between: [B, T], section: s, material: steel, z_axis: [0,0,1]}]
joints:
  j1: {type: revolute, between: [ground.O, link1.O], axis: [0,0,1], stiffness: {rx: 1e5}}
  j2: {type: prismatic, between: [link1.A, link2.A], axis: [1,0,0], stiffness: {tx: 1e6}}
  j3: {type: revolute, between: [link2.B, link3.B], axis: [0,0,1]}
tcp: link3.T
actuated: [j1, j2, j3]
task: [x, y, rz]
