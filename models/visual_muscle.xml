<!-- Two-segment leg driven by a knee-extensor muscle-tendon complex (paper Fig. 1, right):
     thigh, knee, shank and the MTC spanning the front of the knee at the lever arm.
     Lengths are set by bipedmj.render every frame. -->
<mujoco model="visual_muscle">
  <include file="visual_common.xml"/>
  <worldbody>
    <body name="thigh" mocap="true"><geom name="thigh" class="leg" size="0.03 0.25"/></body>
    <body name="shank" mocap="true"><geom name="shank" class="leg" size="0.025 0.25"/></body>
    <body name="knee" mocap="true"><geom name="knee" type="sphere" size="0.045" material="joint"/></body>
    <body name="mtc" mocap="true"><geom name="mtc" class="leg" size="0.022 0.2"/></body>
  </worldbody>
</mujoco>
