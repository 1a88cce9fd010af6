"""Index layout of the flat parameter and state arrays shared by the C kernel (kernel.c) and the
Python reference stepper (reference.py). Keep the two files and this one in step."""

# Per-channel parameters (rows of P, n_ch x NP).
C_SUP, B_SUP, C_VENT, B_VENT, C_EXH, B_EXH, C_LEAK, B_LEAK = range(8)
D_ON, D_OFF, DX_ON, DX_OFF = range(8, 12)
V0, DV_DTH, DV_DP, WN, ZETA, STUCK_SUP, STUCK_EXH, TABLE_DP = range(12, 20)
K_CH, K_FAST, HEAT = 20, 21, 22   # chamber: slow (static) and fast polytropic index, thermal rate 1/s (ChamberConfig)
LAM_LEAK = 23                     # chamber: laminar leak, m^3 (ANR) / (s Pa gauge)
NP = 24

# Global parameters (GP).
G_PATM, G_K, G_RHO_A, G_RHO_ANR, G_QFREE, G_PMAX, G_PUMP_SCALE, G_VS, G_HMAX, G_TAU, G_RLAM = range(11)
NGP = 11

# Per-channel state (rows of S, n_ch x NS).
S_M, S_TH, S_OM, S_VS_ACT, S_VS_CMD, S_VS_T, S_VE_ACT, S_VE_CMD, S_VE_T, S_PLAG, S_P, S_DP = range(12)
NS = 12                    # S_DP: chamber pressure above the static law while the air is off ambient temperature

# Global state (GS): supply mass, cumulative pump inflow mass, cumulative mass vented to atmosphere, time.
GS_MS, GS_IN, GS_OUT, GS_T = range(4)
NGS = 4

TABLE_N = 64
