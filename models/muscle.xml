<!-- The muscle-driven two-segment runner of bipedmj: the segmented leg (segmented.xml, read
     its header) with one knee-extensor muscle-tendon complex (the paper's Fig. 1, right).

     The muscle is the actuator `mtc`: dyntype "user" with two activation states, the
     activation act and the CE length l_ce / l_opt, so MuJoCo's RK4 integrates them with the
     mechanics. Their rates come from bipedmj's mjcb_act_dyn (eqs. 10-12, with the delayed
     positive force feedback of eq. (11) read from a delay line in mjData.userdata); the leg
     force from mjcb_control. The actuator's own gain is zero: the muscle acts on the body
     through the leg force, as in the paper.

     In plain MuJoCo (no callbacks) the activations stay constant and the knee's joint
     spring stands in for the muscle, so the scene bounces once as the passive leg does. In
     bipedmj's engine the spring is removed. Defaults: Geyer, Seyfarth & Blickhan 2003
     (leg length 0.99 m at touchdown: knee angle 163.8 deg). -->
<mujoco model="bipedmj_muscle">
  <include file="_options.xml"/>
  <worldbody>
    <include file="_two_segment_runner.xml"/>
  </worldbody>
  <equality>
    <connect name="hip" site1="hip" site2="body_hip" solref="0.002 1"/>
  </equality>
  <actuator>
    <general name="mtc" joint="knee" dyntype="user" actdim="2" gainprm="0" biasprm="0 0 0"/>
  </actuator>
  <keyframe>
    <!-- touchdown at 5 m/s, phi0 = 22 deg, knee at 163.78 deg (leg length 0.99 m);
         act: activation 0.01 (stim0) and l_ce / l_opt 0.62 (isometric at stim0) -->
    <key name="touchdown" qpos="0 0.9179120160211195 0.3708605274817529 0 0.2424329621143252 2.8585137069409385"
         qvel="5 0 5 0 0 0" act="0.01 0.62"/>
  </keyframe>
</mujoco>
