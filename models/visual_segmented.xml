<!-- Passive two-segment leg (paper Fig. 1, middle): thigh, knee with its torsion spring,
     shank. The knee points forwards. Lengths are set by bipedmj.render every frame. -->
<mujoco model="visual_segmented">
  <include file="visual_common.xml"/>
  <worldbody>
    <body name="thigh" mocap="true"><geom name="thigh" class="leg" size="0.03 0.25"/></body>
    <body name="shank" mocap="true"><geom name="shank" class="leg" size="0.025 0.25"/></body>
    <body name="knee" mocap="true">
      <geom name="knee" type="sphere" size="0.045" material="joint"/>
      <!-- the torsion spring: a disc around the knee axis (y), coloured by load -->
      <geom name="knee_spring" type="cylinder" size="0.075 0.012" euler="90 0 0" material="leg"/>
    </body>
  </worldbody>
</mujoco>
