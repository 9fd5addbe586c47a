# A two-span continuous beam along x: pinned at A, on rollers at B (an
# interior support) and C, loaded at B (issue 18: output at a partly held
# point). The rollers hold ty and tz only; the pin also holds tx and the
# torsion rx, so that the beam is not a mechanism in 3D. Explicit section
# values, so that the closed forms of tests/test_partial_support.py use
# the same numbers. One element per span: Euler-Bernoulli beams under
# nodal loads are exact.
name: two-span continuous beam on a pin and two rollers
materials: {steel: {E: 210e9, G: 80e9}}
sections: {bar: {A: 8.0e-4, Iy: 1.2e-7, Iz: 3.0e-8, J: 5.0e-8}}
bodies:
  ground: {type: ground, points: {A: [0, 0, 0], B: [0.6, 0, 0], C: [1.5, 0, 0]}}
  beam:
    type: flexible
    points: {A: [0, 0, 0], B: [0.6, 0, 0], C: [1.5, 0, 0]}
    beams:
      - {between: [A, B], section: bar, material: steel, z_axis: [0, 0, 1]}
      - {between: [B, C], section: bar, material: steel, z_axis: [0, 0, 1]}
joints:
  pin: {type: fixed, between: [ground.A, beam.A], stiffness: {ry: 0, rz: 0}}
  roller_b: {type: fixed, between: [ground.B, beam.B], stiffness: {tx: 0, rx: 0, ry: 0, rz: 0}}
  roller_c: {type: fixed, between: [ground.C, beam.C], stiffness: {tx: 0, rx: 0, ry: 0, rz: 0}}
tcp: beam.B
outputs: {end: beam.C}
