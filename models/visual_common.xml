<!-- Shared scene of the gait videos: sky, light, a textured ground and the camera rig.
     Visual only: nothing here collides or has mass; bipedmj.render moves the mocap bodies
     to the sampled gait every frame and calls mj_forward. Included by visual_<model>.xml. -->
<mujoco>
  <visual>
    <!-- offscreen buffer large enough for 1080p videos -->
    <global offwidth="1920" offheight="1080" azimuth="90" elevation="-10"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <rgba haze="0.85 0.9 0.95 1"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.85 0.95" rgb2="0.98 0.98 1"
             width="256" height="256"/>
    <!-- one texture tile per metre (texuniform): 0.5 m squares with white edges, so forward
         motion reads off the ground -->
    <texture name="ground" type="2d" builtin="checker" rgb1="0.72 0.74 0.70" rgb2="0.60 0.63 0.58"
             mark="edge" markrgb="0.95 0.95 0.95" width="256" height="256"/>
    <material name="ground" texture="ground" texrepeat="1 1" texuniform="true" reflectance="0"/>
    <material name="marker" rgba="0.25 0.25 0.3 1"/>
    <material name="body" rgba="0.15 0.25 0.55 1" specular="0.4" shininess="0.5"/>
    <material name="leg" rgba="0.55 0.6 0.7 1"/>
    <material name="joint" rgba="0.2 0.2 0.25 1"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0" group="0"/>
    <default class="leg">
      <geom type="capsule" material="leg" size="0.02 0.25"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 -4 8" dir="0.2 0.5 -1" directional="true" castshadow="true"
           diffuse="0.6 0.6 0.6"/>
    <!-- a world-fixed camera for the first metres of the run -->
    <camera name="fixed" pos="2.5 -8 1.0" xyaxes="1 0 0 0 0 1" fovy="45"/>

    <!-- the ground follows the body in whole metres (one texture tile), so it looks fixed -->
    <body name="ground" mocap="true">
      <geom name="ground" type="plane" size="40 3 0.1" material="ground"/>
      <!-- metre posts on the far side of the plane of motion -->
      <geom name="post_-6" type="box" pos="-6 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_-5" type="box" pos="-5 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_-4" type="box" pos="-4 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_-3" type="box" pos="-3 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_-2" type="box" pos="-2 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_-1" type="box" pos="-1 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_0" type="box" pos="0 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_1" type="box" pos="1 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_2" type="box" pos="2 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_3" type="box" pos="3 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_4" type="box" pos="4 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_5" type="box" pos="5 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
      <geom name="post_6" type="box" pos="6 0.8 0.08" size="0.025 0.025 0.08" material="marker"/>
    </body>

    <!-- the camera rig follows the body horizontally; the cameras look along +y, pitched
         8 deg down (y axis 0 sin8 cos8) so the frame holds the leg and the ground, not sky -->
    <body name="rig" mocap="true">
      <camera name="side" pos="0 -2.9 0.95" xyaxes="1 0 0 0 0.139 0.990" fovy="45"/>
      <camera name="wide" pos="0 -6.5 1.5" xyaxes="1 0 0 0 0.139 0.990" fovy="45"/>
      <camera name="close" pos="0 -1.8 0.8" xyaxes="1 0 0 0 0.139 0.990" fovy="45"/>
    </body>

    <!-- the point mass -->
    <body name="body" mocap="true">
      <geom name="body" type="sphere" size="0.11" material="body"/>
    </body>
    <body name="foot" mocap="true">
      <geom name="foot" type="sphere" size="0.03" material="joint"/>
    </body>
  </worldbody>
</mujoco>
