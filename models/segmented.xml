<!-- The passive two-segment runner of bipedmj: a point mass on a leg of two segments with a
     knee hinge and a knee torsion spring (the paper's Fig. 1, middle).

     As slip.xml (read its header): the body on two slides, and the leg as a chain rooted at
     the world through the foot: foot (x, z slides) -> shank (hinge at the foot) -> thigh
     (the knee hinge, qpos = the knee angle psi, pi = straight) -> hip site. The knee bends
     forwards; shank angle = phi - (pi - psi)/2 for a leg angle phi.

     Plain MuJoCo: a physical runner (the `hip` connect, the knee's joint spring with rest
     angle psi0, friction at the foot) that bounces once from the keyframe and falls.
     bipedmj's engine: the paper's massless leg (constraint, contacts and spring removed; the
     force law of eq. (6) applied along the leg to the body; the leg placed kinematically).
     Defaults: s = 0.5 m, psi0 = 170 deg, c = 705 N m/rad, 80 kg. -->
<mujoco model="bipedmj_segmented">
  <include file="_options.xml"/>
  <worldbody>
    <include file="_two_segment_runner.xml"/>
  </worldbody>
  <equality>
    <connect name="hip" site1="hip" site2="body_hip" solref="0.002 1"/>
  </equality>
  <keyframe>
    <!-- touchdown at 5 m/s, phi0 = 22 deg, knee at psi0 = 170 deg (r0 = 0.99619 m) -->
    <key name="touchdown" qpos="0 0.9236556400757017 0.37318110223114176 0 0.2967059728390361 2.9670597283903604"
         qvel="5 0 5 0 0 0"/>
  </keyframe>
</mujoco>
