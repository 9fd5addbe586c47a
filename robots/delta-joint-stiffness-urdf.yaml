# The reference Delta of robots/delta-joint-stiffness.yaml as a URDF sidecar:
# the URDF robots/delta.urdf (the perfect-joint Delta, written by
# `pkm export robots/delta.yaml --to urdf`) with the paper's joint
# stiffness model (eq. 42) on every passive revolute joint, merged over
# the URDF's own structural data. Units: the URDF's (m, N, rad).
urdf: delta.urdf
name: reference Delta (joint stiffness)
parameters:
  K_a: 2.0e7        # N/m
  K_r: 5.0e7        # N/m
  K_rr: 2.0e4       # N·m/rad
joints:
  c1_elbow: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c1_upper1: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c1_upper2: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c1_lower1: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c1_lower2: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c1_wrist: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c2_elbow: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c2_upper1: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c2_upper2: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c2_lower1: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c2_lower2: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c2_wrist: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c3_elbow: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c3_upper1: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c3_upper2: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c3_lower1: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c3_lower2: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
  c3_wrist: {stiffness: {tx: K_a, ty: K_r, tz: K_r, rx: 0, ry: K_rr, rz: K_rr}}
