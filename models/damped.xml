<!-- The spring-damper runner with a hip torque of bipedmj (bipedmj/legs/damped.py, after
     Shen & Seipel 2012, Bioinspir Biomim 7:046010): a point mass on a slider-hinge leg whose
     slider is a spring (k, rest length r0) with a viscous damper (c) in parallel. The same
     pattern, and the same joint names, as slip.xml.

     Two kinematically separate parts:
     * body: the whole body mass as a point mass on two slides (x forward, z up);
     * the leg, a chain rooted at the world through the foot: foot (x, z slides) -> leg
       (hinge at the foot: the leg angle) -> upper leg (slider: the leg length) -> hip site.

     Opened on its own (python -m mujoco.viewer --mjcf=damped.xml) this is a physical pogo
     stick with a damped spring: the hip is held at the body by the `hip` connect
     constraint, the slider's joint spring and damper are the leg's, the foot stands on the
     floor by friction. It has no hip torque: a torque between leg and body needs a joint
     between them, which the point mass does not have (the `hip` constraint is a pin). From
     the keyframe `touchdown` (5 m/s, phi0 = 22 deg, foot on the floor) the runner bounces
     through one stance, losing energy to the damper, and then falls: nothing holds the
     leg's angle in flight.

     bipedmj's engine (bipedmj.engine.model.build_model) compiles the same file as the
     model's massless leg: it removes the `hip` constraint, the contacts and the joint's
     passive spring and damper, applies the force law F = k (r0 - r) - c rdot along the leg
     and the hip torque's force tau / r across it to the body (mjcb_control, at every RK4
     stage), and places the leg kinematically after every step (stance: foot at the
     touchdown point; flight: touchdown pose below the body). The leg's masses then never
     act on the body, which moves exactly as the model's point mass. Touchdown is the foot's
     distance to the floor from MuJoCo's collision functions; lift-off is the leg force
     back at zero (before the spring's rest length, with damping). Lengths, masses,
     gravity, the spring and the damper are set from bipedmj's parameter set; the numbers
     here are its defaults (80 kg, r0 = 1 m, k = 20 kN/m, c = 100 N s/m). -->
<mujoco model="bipedmj_damped">
  <include file="_options.xml"/>
  <worldbody>
    <light name="sun" pos="0 -3 5" dir="0 0.5 -1" directional="true"/>
    <!-- the ground plane is lowered by the foot radius: the foot POINT (the sphere centre)
         touches it at z = 0, the reference's ground -->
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
      <body name="leg" gravcomp="1">
        <!-- axis -y: a leg angle phi > 0 puts the foot ahead of the hip -->
        <joint name="leg_angle" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 0.25" mass="0.05" diaginertia="1e-3 1e-3 1e-5"/>
        <geom name="leg_lower" fromto="0 0 0 0 0 0.55"/>
        <body name="leg_upper" pos="0 0 1" gravcomp="1">
          <!-- qpos = the leg length r (ref = r0); the joint's spring and damper are the
               leg's spring k and damper c (the damper acts in both directions here; the
               engine's force law is unilateral) -->
          <joint name="leg_length" type="slide" axis="0 0 1" ref="1" springref="1"
                 stiffness="20000" damping="100"/>
          <inertial pos="0 0 -0.2" mass="0.05" diaginertia="1e-3 1e-3 1e-5"/>
          <geom name="leg_upper_geom" fromto="0 0 0 0 0 -0.45" size="0.018"/>
          <site name="hip" size="0.012"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <!-- the leg's top held at the body (plain MuJoCo only; the engine removes it) -->
    <connect name="hip" site1="hip" site2="body_hip" solref="0.002 1"/>
  </equality>
  <keyframe>
    <!-- touchdown at 5 m/s, phi0 = 22 deg: body at (0, r0 cos phi0), foot at
         (r0 sin phi0, 0), leg angle 22 deg, leg at rest length -->
    <key name="touchdown" qpos="0 0.9271838545667874 0.374606593415912 0 0.3839724354387525 1"
         qvel="5 0 5 0 0 0"/>
  </keyframe>
</mujoco>
