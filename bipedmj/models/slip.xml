<!-- Spring-mass (SLIP) runner: the whole body mass is a point mass on two slide joints
     (x forward, z up; no pitch), with a leg on a hip hinge (leg angle, positive forwards) and
     a slider (leg length). Lengths and the body mass are set from SlipParams when the model
     is built (bipedmj.engine.build_model); the numbers below are placeholders. -->
<mujoco model="bipedmj_slip">
  <include file="engine_common.xml"/>
  <worldbody>
    <body name="body" childclass="body">
      <joint name="body_x" type="slide" axis="1 0 0"/>
      <joint name="body_z" type="slide" axis="0 0 1"/>
      <!-- body mass from params.mass; the point mass carries no rotational inertia worth
           mentioning (no pitch joint), the tiny inertia only keeps the compiler happy -->
      <inertial pos="0 0 0" mass="80" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="body_geom"/>
      <site name="hip" size="0.01"/>
      <body name="leg" childclass="leg">
        <!-- axis -y: a positive leg angle puts the foot ahead of the body -->
        <joint name="leg_angle" type="hinge" axis="0 -1 0"/>
        <!-- MuJoCo needs a mass on every moving body: 1e-6 kg sitting on the hip axis, where
             it moves exactly with the body; the engine subtracts it from the body mass, so
             the mass at the hip is params.mass. Its 1e-10 kg m^2 rotational inertia loads
             the body with < 1e-6 N (leg angular accelerations are ~10 rad/s^2). -->
        <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-10 1e-10 1e-10"/>
        <body name="foot" pos="0 0 -1">
          <!-- qpos of this slider is the leg length r (ref = r0 at the model pose) -->
          <joint name="leg_length" type="slide" axis="0 0 -1" ref="1"/>
          <!-- Foot mass 1e-3 of the body mass. It never acts on the body: the hip hinge and
               the slider leave the foot two free planar DOF, so forces on the foot (contact,
               pin, gravity, its own inertia) reach the body only through the leg force,
               which comes from the force law alone. Its size only sets how hard the stance
               pin must work (the pin's error scales with the foot's free acceleration
               F/m_foot), so it is not made smaller than needed. -->
          <inertial pos="0 0 0" mass="0.08" diaginertia="1e-8 1e-8 1e-8"/>
          <geom name="foot" class="foot" size="0.02"/>
        </body>
        <geom name="leg_geom" fromto="0 0 0 0 0 -1"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <!-- Stance pin: holds the foot point at the touchdown point (eq_data set at touchdown,
         active only in stance). timeconst is set to 2 timesteps when the model is built (the
         smallest value MuJoCo integrates stably); solimp at its hardest. -->
    <connect name="pin" body1="foot" anchor="0 0 0" active="false"
             solref="2e-5 1" solimp="0.9999 0.9999 0.001"/>
  </equality>
  <actuator>
    <!-- the leg force: ctrl = generalized force on the leg joint, written by the control
         callback from the force law -->
    <motor name="leg_force" joint="leg_length" gear="1"/>
  </actuator>
</mujoco>
