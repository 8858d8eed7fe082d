<!-- Telescopic spring leg of the SLIP model (paper Fig. 1, left): a tube from the body, a
     rod from the foot sliding in it, and a coil between them. Segment lengths are set by
     bipedmj.render every frame (geom_size), the values here are placeholders. -->
<mujoco model="visual_slip">
  <include file="visual_common.xml"/>
  <worldbody>
    <body name="tube" mocap="true"><geom name="tube" class="leg" size="0.035 0.2"/></body>
    <body name="rod" mocap="true"><geom name="rod" class="leg" size="0.018 0.2"/></body>
    <body name="coil0" mocap="true"><geom name="coil0" class="leg" size="0.012 0.05"/></body>
    <body name="coil1" mocap="true"><geom name="coil1" class="leg" size="0.012 0.05"/></body>
    <body name="coil2" mocap="true"><geom name="coil2" class="leg" size="0.012 0.05"/></body>
    <body name="coil3" mocap="true"><geom name="coil3" class="leg" size="0.012 0.05"/></body>
    <body name="coil4" mocap="true"><geom name="coil4" class="leg" size="0.012 0.05"/></body>
    <body name="coil5" mocap="true"><geom name="coil5" class="leg" size="0.012 0.05"/></body>
    <body name="coil6" mocap="true"><geom name="coil6" class="leg" size="0.012 0.05"/></body>
    <body name="coil7" mocap="true"><geom name="coil7" class="leg" size="0.012 0.05"/></body>
  </worldbody>
</mujoco>
