"""Array layouts of the reference kernels: stance state, stride output, scratch rows.

One place for the indices the compiled kernels and their Python wrapper share (the packed
parameter vector's layout is :mod:`bipedmj.slots` and each leg's module).
"""

from __future__ import annotations

# Stance state (dimensionless polar coordinates about the foot; muscle: activation and SE
# elongation (l_se - l_slack)/l_opt). Trajectories and outputs report the CE length l_ce/l_opt.
Y_RHO, Y_PHI, Y_DRHO, Y_DPHI, Y_ACT, Y_SIG = range(6)

# Stride output
(O_VX, O_VY, O_T_STANCE, O_T_FLIGHT, O_RHO_LO, O_PHI_LO, O_DRHO_LO, O_DPHI_LO, O_DRHO_TD,
 O_DPHI_TD, O_RHO_MIN, O_F_PEAK, O_STEPS, O_APEX, O_ACT_LO, O_LAM_LO, O_REASON,
 O_LIFTED) = range(18)
N_OUT = 18

# Scratch rows of the (W_ROWS + the leg's memory's rows) x W_COLS work array: stages, dense
# output, states; a leg's memory keeps its own scratch in the rows past W_ROWS
W_K, W_F7, W_Y, W_YNEW, W_TMP, W_F0, W_Y0 = 0, 16, 23, 24, 25, 26, 27
W_ROWS = 28
W_COLS = 6

#: accepted + rejected steps allowed in one stance
MAX_STEPS = 200_000
