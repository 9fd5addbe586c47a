# A slider on a cylindrical joint with springs, driven through a spherical
# joint: regular at every pose tried, yet the exact Lagrange solve finds a
# spurious free motion at some poses (found in the review of issue 6).
name: cylindrical slider
materials: {steel: {E: 210e9, nu: 0.3}}
sections: {s: {shape: circle, diameter: 0.02}, r: {shape: rectangle, width: 0.03, height: 0.015}}
bodies:
  ground: {type: ground, points: {O: [0,0,0], G: [0.6,0.8,0]}}
  arm1:
    type: flexible
    points: {O: [0,0,0], A: [0.5,0,0]}
    beams: [{between: [O, A], section: s, material: steel, elements: 2}]
  slider:
    type: rigid
    points: {A: [0.5,0,0], T: [0.7,0.1,0.1], B: [0.6,0.3,0]}
  carriage:
    type: flexible
    points: {G: [0.6,0.8,0], C: [0.8,0.6,0]}
    beams: [{between: [G, C], section: r, material: steel, z_axis: [0,0,1]}]
  link2:
    type: flexible
    points: {C: [0.8,0.6,0], B: [0.6,0.3,0]}
    beams: [{between: [C, B], section: r, material: steel, z_axis: [0,0,1], elements: 2}]
joints:
  m1: {type: revolute, between: [ground.O, arm1.O], axis: [0,0,1]}
  cyl: {type: cylindrical, between: [arm1.A, slider.A], axis: [1,0,0], stiffness: {tx: 2e6, rx: 3e3}}
  m2: {type: prismatic, between: [ground.G, carriage.G], axis: [0,1,0]}
  rc: {type: revolute, between: [carriage.C, link2.C], axis: [0,0,1]}
  sb: {type: spherical, between: [link2.B, slider.B]}
tcp: slider.T
actuated: [m1, m2]
