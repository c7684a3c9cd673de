"""Where each quantity sits in the cable kernels' packed arrays (:mod:`cosim.physics.cable.kernels`).

``P_*``: the packed scalar parameters ``par``; ``W_*`` and ``S_*``: the rows of the work arrays
(vectors (n, 3) and scalars (n,) per node); ``C_*``: the counters and flags of the model buffer
(:func:`cosim.physics.cable.kernels.buffer_views`). The kernels read them as compile-time constants.
"""

from __future__ import annotations

# Packed scalar parameters.
P_LINK_LENGTH = 0
P_DIAMETER = 1
P_DRAG_NORMAL = 2
P_DRAG_TANGENTIAL = 3
P_DROGUE_CDA = 4
P_GRAVITY = 5
P_CONSTANT_DENSITY = 6
P_BAUMGARTE_OMEGA = 7
P_ALLOW_SLACK = 8
P_WIND_CODE = 9
P_WIND_EAST = 10
P_WIND_NORTH = 11
P_WIND_REF_ALT = 12
P_WIND_EXPONENT = 13
P_WIND_FLOOR = 14
P_LOWER_SHARE = 15  # the share of each link's mass and drag on its lower node (1 paper, 1/2 split)
P_LINK_MASS = 16  # mu l, the mass of one link
P_GUST = 17  # 1 when the gusts of W_GUST and P_TOW_GUST_* are added to the wind (a turbulent flight)
P_TOW_GUST_X = 18  # the gust at the tow point (ENU) [m/s]
P_TOW_GUST_Y = 19
P_TOW_GUST_Z = 20
N_PARAMS = 21

# Rows of the work arrays: vectors (n, 3) and scalars (n,) per node.
W_FORCE = 0  # external force on each node
W_TANGENT = 1  # unit link tangents
W_STAGE_Q = 2  # RK4 stage state
W_STAGE_V = 3
W_ACCELERATION = 4  # the stage's accelerations
W_SUM_Q = 5  # the RK4 weighted sums of the stage derivatives
W_SUM_V = 6
W_SAVED_Q = 7  # the end state of the last host step (to reuse its evaluation at the next start)
W_SAVED_V = 8
W_GUST = 9  # an input, not work: the gust at each node, read only when par[P_GUST] is set
N_WORK_VECTORS = 10
S_LENGTH = 0  # link lengths
S_LOWER = 1  # the tridiagonal tension system
S_DIAG = 2
S_UPPER = 3
S_RHS = 4
S_SWEEP_C = 5  # the Thomas sweep
S_SWEEP_D = 6
S_TENSION = 7  # the stage's tensions
S_UNIT_RESPONSE = 8  # the tension system's solution for a unit right-hand side in row 1
S_INVERSE_MASS = 9  # 1 / m_j, once per evaluation (the same quotient every loop below used to form)
N_WORK_SCALARS = 10

# Counters and flags of the model buffer (see buffer_views).
C_RATE = 0  # the cable's fastest rate after the last step [1/s] (chooses the next sub-step count)
C_HAS_ACCELERATION = 1  # 1 when the tow point's acceleration at the current time is known
C_STEPS = 2  # host steps taken
C_RK4_STEPS = 3  # RK4 steps taken
C_END_KEPT = 4  # 1 when the work arrays hold the end state's evaluation (kernels._keep_end)
C_END_DRAG_RATE = 5  # its drag rate [1/s]
C_FULL_STARTS = 6  # host steps whose start state was evaluated afresh (a cost counter)
N_COUNTERS = 7
