<!-- The floor, the body and the two-segment leg shared by segmented.xml and muscle.xml
     (included into their worldbody; read segmented.xml for what the parts are). -->
<mujoco>
  <light name="sun" pos="0 -3 5" dir="0 0.5 -1" directional="true"/>
  <geom name="floor" type="plane" size="0 0 0.05" pos="0 0 -0.02" condim="3" friction="1"
        solref="0.002 1" rgba="0.8 0.8 0.8 1"/>
  <body name="body">
    <joint name="body_x" type="slide" axis="1 0 0"/>
    <joint name="body_z" type="slide" axis="0 0 1"/>
    <inertial pos="0 0 0" mass="80" diaginertia="1 1 1"/>
    <geom name="body_geom" type="sphere" size="0.08" contype="1" conaffinity="1"
          rgba="0.9 0.6 0.2 1"/>
    <site name="body_hip" size="0.01"/>
  </body>
  <body name="foot" childclass="leg" gravcomp="1">
    <joint name="foot_x" type="slide" axis="1 0 0"/>
    <joint name="foot_z" type="slide" axis="0 0 1"/>
    <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
    <geom name="foot" type="sphere" size="0.02" contype="1" conaffinity="1" condim="3"
          solref="0.002 1" rgba="0.8 0.2 0.2 1"/>
    <body name="shank" gravcomp="1">
      <joint name="shank_angle" type="hinge" axis="0 -1 0"/>
      <inertial pos="0 0 0.25" mass="0.05" diaginertia="1e-3 1e-3 1e-5"/>
      <geom name="shank_geom" fromto="0 0 0 0 0 0.5"/>
      <body name="thigh" pos="0 0 0.5" gravcomp="1">
        <!-- axis +y with ref pi: qpos is the knee angle psi; the joint spring is the
             knee's torsion spring (stiffness c, rest angle psi0) -->
        <joint name="knee" type="hinge" axis="0 1 0" ref="3.141592653589793"
               springref="2.9670597283903604" stiffness="705"/>
        <inertial pos="0 0 0.25" mass="0.05" diaginertia="1e-3 1e-3 1e-5"/>
        <geom name="thigh_geom" fromto="0 0 0 0 0 0.5" size="0.018"/>
        <site name="hip" pos="0 0 0.5" size="0.012"/>
      </body>
    </body>
  </body>
</mujoco>
