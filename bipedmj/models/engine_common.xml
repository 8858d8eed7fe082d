<!-- Shared options and defaults of the engine's leg models (included by slip.xml and
     segmented.xml). Sizes and masses that depend on the model parameters are placeholders here:
     bipedmj.engine sets them from the parameter dataclasses through MjSpec before compiling. -->
<mujoco>
  <compiler angle="radian" autolimits="true"/>
  <!-- Semi-implicit Euler: first order, symplectic for the conservative legs; the engine's
       timestep (default 1e-5 s, see engine.DEFAULT_TIMESTEP) overrides this value.
       Gravity is overwritten from params.gravity. The planar model has no y motion, so
       integration in 3-D costs nothing extra. -->
  <option timestep="1e-5" integrator="Euler" gravity="0 0 -9.81"
          noslip_iterations="0">
    <!-- no energy or warmstart dependence between runs: reruns are bit-identical -->
    <flag warmstart="disable"/>
  </option>
  <size memory="1M"/>
  <default>
    <default class="leg">
      <!-- leg joints: no damping, armature, friction loss or limits; the leg force law is the
           only load on them -->
      <joint damping="0" armature="0" frictionloss="0" limited="false"/>
      <!-- leg segments are drawn but never collide; only the foot touches the ground -->
      <geom contype="0" conaffinity="0" type="capsule" size="0.01" rgba="0.3 0.3 0.8 1"/>
      <default class="foot">
        <!-- Foot: a small sphere, the only colliding geom; it registers touchdown (the
             contact list). condim 1, frictionless: the stance pin (slip.xml) is the paper's
             fixed pivot and holds the foot tangentially with no slip. A frictional contact at
             the sphere's surface would also put a torque (friction x radius) on the foot,
             which the slider passes to the hip: 1.3 N on the body, an energy loss of 3e-4
             per stride, measured. A normal force acts through the sphere centre: no torque.
             solref/solimp: stiff (timeconst 2 ms, critically damped) and near-hard; it only
             carries part of the foot's load next to the pin. -->
        <geom type="sphere" contype="1" conaffinity="1" condim="1"
              solref="0.002 1" solimp="0.99 0.9999 0.001" rgba="0.8 0.2 0.2 1"/>
      </default>
    </default>
    <default class="body">
      <joint damping="0" armature="0" limited="false"/>
      <!-- the body is a point mass: its geom is for looks and never collides -->
      <geom contype="0" conaffinity="0" type="sphere" size="0.08" rgba="0.9 0.6 0.2 1"/>
    </default>
  </default>
</mujoco>
