<!-- Options, visuals and defaults shared by the runner models (included by slip.xml,
     segmented.xml and muscle.xml). -->
<mujoco>
  <compiler angle="radian" autolimits="true"/>
  <option timestep="1e-3" integrator="RK4" gravity="0 0 -9.81">
    <flag warmstart="disable"/>
  </option>
  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>
  <default>
    <default class="leg">
      <joint damping="0" armature="0" limited="false"/>
      <geom contype="0" conaffinity="0" type="capsule" size="0.012" rgba="0.3 0.3 0.8 1"/>
    </default>
  </default>
</mujoco>
