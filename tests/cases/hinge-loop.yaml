# A TCP on a rigid plate hinged to a second rigid plate by two coaxial
# revolutes: the relations close a loop in the TCP's own component, so the
# reduced model must change its unknowns so that the TCP's DOFs come first
# (review of issue 6: the batched path gave a stiffness 142 % off).
name: hinge loop around the TCP
materials: {steel: {E: 210e9, nu: 0.3}}
sections: {s: {shape: circle, diameter: 0.03}}
bodies:
  ground: {type: ground, points: {g1: [0,0.3,0], g2: [0.5,-0.5,0], g3: [1,0.3,0]}}
  post1:
    type: flexible
    points: {b: [0,0.3,0], t: [0,0.3,1]}
    beams: [{between: [b, t], section: s, material: steel, elements: 2}]
  post3:
    type: flexible
    points: {b: [1,0.3,0], t: [1,0.3,1]}
    beams: [{between: [b, t], section: s, material: steel, elements: 2}]
  post2:
    type: flexible
    points: {b: [0.5,-0.5,0], t: [0.5,-0.5,1]}
    beams: [{between: [b, t], section: s, material: steel, elements: 2}]
  plate:
    type: rigid
    points: {P: [0.5,0.2,1.1], a1: [0,0,1], a2: [1,0,1], q: [0,0.3,1], q3: [1,0.3,1]}
  plate2:
    type: rigid
    points: {c1: [0,0,1], c2: [1,0,1], d: [0.5,-0.5,1]}
joints:
  f1: {type: revolute, between: [ground.g1, post1.b], axis: [1,0,0]}
  f3: {type: fixed, between: [ground.g3, post3.b]}
  f2: {type: fixed, between: [ground.g2, post2.b]}
  t1: {type: spherical, between: [post1.t, plate.q]}
  t3: {type: spherical, between: [post3.t, plate.q3]}
  t2: {type: fixed, between: [post2.t, plate2.d]}
  h1: {type: revolute, between: [plate.a1, plate2.c1], axis: [1,0,0]}
  h2: {type: revolute, between: [plate.a2, plate2.c2], axis: [1,0,0]}
tcp: plate.P
actuated: [f1]
