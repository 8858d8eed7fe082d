<!-- Two-segment runner (passive knee spring or muscle): point-mass body on two slide joints,
     thigh on a hip hinge, shank on a knee hinge, the foot at the shank's end. The qpos of
     the knee is the paper's knee angle psi (pi = straight). Segment lengths and the body mass
     are set from SegmentedParams / MuscleParams when the model is built; placeholders here. -->
<mujoco model="bipedmj_segmented">
  <include file="engine_common.xml"/>
  <worldbody>
    <body name="body" childclass="body">
      <joint name="body_x" type="slide" axis="1 0 0"/>
      <joint name="body_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="80" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="body_geom"/>
      <site name="hip" size="0.01"/>
      <body name="thigh" childclass="leg">
        <joint name="hip" type="hinge" axis="0 -1 0"/>
        <!-- the paper's segments are massless; MuJoCo needs a mass on every moving body:
             1e-6 kg on the hip axis, subtracted from the body mass (see slip.xml) -->
        <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-10 1e-10 1e-10"/>
        <geom name="thigh_geom" fromto="0 0 0 0 0 -0.5"/>
        <body name="shank" pos="0 0 -0.5">
          <!-- axis -y and ref = pi: qpos is the knee angle psi, flexion bends the knee
               forwards; the massless knee of the paper -->
          <joint name="knee" type="hinge" axis="0 -1 0" ref="3.141592653589793"/>
          <!-- 1e-6 kg placed at the foot end of the shank: pinned in stance, it never moves
               then; in flight the leg is placed kinematically -->
          <inertial pos="0 0 -0.5" mass="1e-6" diaginertia="1e-10 1e-10 1e-10"/>
          <geom name="shank_geom" fromto="0 0 0 0 0 -0.5"/>
          <body name="foot" pos="0 0 -0.5">
            <inertial pos="0 0 0" mass="0.08" diaginertia="1e-8 1e-8 1e-8"/>
            <geom name="foot" class="foot" size="0.02"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="pin" body1="foot" anchor="0 0 0" active="false"
             solref="2e-5 1" solimp="0.9999 0.9999 0.001"/>
  </equality>
  <actuator>
    <!-- knee torque = leg force x dr/dpsi, written by the control callback -->
    <motor name="leg_force" joint="knee" gear="1"/>
  </actuator>
</mujoco>
