<!-- Scene of the segmented runner: the leg model, the ground plane, light. The ground plane is
     moved down by the foot radius when the model is built, so the foot *point* (the sphere
     centre) touches at z = 0, the reference's ground. -->
<mujoco model="bipedmj_segmented_scene">
  <include file="segmented.xml"/>
  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>
  <worldbody>
    <light name="sun" pos="0 -3 5" dir="0 0.5 -1" directional="true"/>
    <!-- the ground: frictionless (condim 1) like the foot; MuJoCo takes the larger condim of a
         geom pair, so both must say 1 (see engine_common.xml, class foot) -->
    <geom name="floor" type="plane" size="0 0 0.05" pos="0 0 -0.02" condim="1" rgba="0.8 0.8 0.8 1"/>
  </worldbody>
</mujoco>
