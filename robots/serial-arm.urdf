<?xml version="1.0"?>
<!--
  A plain planar serial arm (3R) written as URDF, with link stiffness data
  in the pkm extension element: a vertical shoulder (revolute about z), an upper arm
  0.5 m and a forearm 0.4 m (aluminium tubes, one beam each), an elbow
  about z whose frame is rolled 90° about x (so its axis is written as the
  frame's y) and turned 0.5 rad about z, and a rigid tool on a wrist
  (continuous, about z; in the forearm's rolled frame its axis is y) at the
  forearm's end. Task coordinates: x, y and the tool's turn rz. At the zero configuration the forearm is bent by 0.5 rad
  in the horizontal plane (a straight arm would be a singular
  configuration: the file's configuration seeds the pose solver).

  At elbow = -0.5 rad (-28.6479°) the arm is straight along x at
  z = 0.3 m; with the joints locked (actuated, no actuator stiffness) it
  is one cantilever of length 0.9 m clamped at the shoulder: tip stiffness
  3EI/L³ across it and EA/L along it (tests/test_urdf.py).
-->
<robot name="serial arm (URDF)" xmlns:pkm="urn:pkmcli:structure:1">
  <link name="base_link"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="100" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.5 0 0" rpy="1.5707963267948966 0 0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="60" velocity="2"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="forearm"/>
    <child link="tool"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <pkm:structure>
    units: {length: m, force: N, angle: deg}
    materials:
      aluminium: {E: 70e9, G: 26e9}
    sections:
      tube: {shape: circular_tube, outer_diameter: 0.05, wall: 0.003}
    links:
      upper_arm:
        type: flexible
        points: {root: [0, 0, 0], end: [0.5, 0, 0]}
        beams:
          - {between: [root, end], section: tube, material: aluminium}
      forearm:
        type: flexible
        points: {root: [0, 0, 0], end: [0.4, 0, 0]}
        beams:
          - {between: [root, end], section: tube, material: aluminium}
      tool:
        points: {tip: [0, 0, 0]}
    tcp: tool.tip
    actuated: [shoulder, elbow, wrist]
    task: [x, y, rz]
  </pkm:structure>
</robot>
