"""Array layouts the MuJoCo engine's compiled code shares with its Python wrapper.

``mjData.userdata`` (float64) holds everything the callbacks need, so that they read only the
mjData they are given (thread safe: one block per simulation):

* U_MAGIC marks a block written by this engine (a blank mjData, or another model in the
  process, is left alone);
* the addresses of the leg's own compiled callbacks (bit patterns of int64 in float64
  slots, read by the process-global callbacks), phase (stance/flight), the foot's pin, the
  body's qpos/dof addresses, the leg's first activation address, the last force and the
  length of the packed vector;
* the leg's packed parameters (its :attr:`bipedmj.legs.base.Leg.pack`) at U_P;
* the leg's own userdata (e.g. the muscle's delay line) from U_LEG on, its
  ``engine_userdata`` slots.
"""

from __future__ import annotations

from ..slots import MAX_PARAMS

(U_MAGIC, U_CONTROL, U_PHASE, U_PINX, U_PINZ, U_QX, U_QZ, U_DX, U_DZ, U_ACT, U_FORCE,
 U_NP, U_ACT_DYN) = range(13)
U_P = 16                      #: packed parameters (the leg's own layout)
U_LEG = U_P + MAX_PARAMS      #: the leg's own userdata
NUD_PASSIVE = U_LEG           #: the block every leg has
#: marks a userdata block written by this engine
MAGIC = 918273.6455463728
FLIGHT, STANCE = 0.0, 1.0

# index table of the stride kernel (int64): joint addresses, geoms, sizes
(I_QX, I_QZ, I_VX, I_VZ, I_QFX, I_QFZ, I_QA, I_QL, I_VFX, I_VFZ, I_VA, I_VL, I_GFOOT,
 I_NQ, I_NV, I_ACT, I_NGROUND, I_GROUND) = range(18)
MAX_GROUND = 8                #: terrain geoms a foot can touch down on
N_IA = I_GROUND + MAX_GROUND

# settings of the stride kernel (float64)
(S_PHI0, S_DT_STANCE, S_DT_FLIGHT, S_THETA) = range(4)
N_SET = 4

# stride output (SI; times from the stride's touchdown)
(O_VX, O_VZ, O_T_STANCE, O_T_FLIGHT, O_LO_X, O_LO_Z, O_LO_VX, O_LO_VZ, O_F_PEAK, O_R_MIN,
 O_APEX, O_STRIDE_X, O_NSTEP_ST, O_NSTEP_FL, O_NEVAL, O_GRAZE, O_REASON, O_NTRAJ,
 O_LIFTED, O_TD_Z) = range(20)
N_OUT = 20

# trajectory rows recorded at every accepted step (optional): time from touchdown, body
# position and velocity, phase, leg force, pin, muscle activation and l_ce / l_opt
(T_T, T_X, T_Z, T_VX, T_VZ, T_PHASE, T_F, T_PINX, T_PINZ, T_ACT, T_LAM) = range(11)
N_TRAJ = 11
