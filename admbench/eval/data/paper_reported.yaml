# Numbers printed in the ADM-Fusion paper (adm_fusion.tex, Tables I-V), transcribed verbatim.
# They are *reported* values (not re-measured here). `fail` means the paper reports a tracking failure;
# `null` means the paper prints "--". Units: t_rel %, r deg/100 m, ATE m, RPE_t mm, RPE_r deg.
format: 1
source: "ADM-Fusion paper, Tables I-V"

kitti_drift:               # Table I: KITTI 05/07/10 and overall (mean as printed by the paper)
  columns: ["05", "07", "10", "overall"]
  rows:
    - {group: LIO,  method: LIO-SAM,  values: {"05": [1.69, 1.28], "07": [2.87, 1.62], "10": [4.97, 2.17], overall: [3.18, 1.69]}}
    - {group: LIO,  method: DEEPLIO,  values: {"05": [1.24, 0.21], "07": [1.92, 0.32], "10": [4.0, 0.51],  overall: [2.38, 0.35]}}
    - {group: LIO,  method: A2DO,     values: {"05": [3.84, 1.85], "07": [3.21, 2.51], "10": [4.80, 1.69], overall: [3.95, 2.02]}}
    - {group: LIO,  method: ADM-Fusion, values: {"05": [3.15, 0.4], "07": [3.92, 0.36], "10": [2.21, 0.49], overall: [3.09, 0.44]}}
    - {group: VIO,  method: ATVIO,    values: {"05": [4.93, 2.40], "07": [3.78, 2.59], "10": [5.71, 2.96], overall: [4.81, 2.65]}}
    - {group: VIO,  method: SelectFusion(Hard), values: {"05": [4.11, 1.49], "07": [3.44, 1.86], "10": [1.51, 0.91], overall: [3.02, 1.42]}}
    - {group: VIO,  method: A2DO,     values: {"05": [2.95, 1.40], "07": [3.98, 2.90], "10": [4.36, 1.52], overall: [3.76, 1.94]}}
    - {group: VIO,  method: ADM-Fusion, values: {"05": [1.96, 0.55], "07": [2.07, 0.81], "10": [2.19, 0.38], overall: [2.07, 0.58]}}
    - {group: LVIO, method: A2DO,     values: {"05": [1.24, 0.44], "07": [1.07, 0.67], "10": [1.77, 0.50], overall: [1.36, 0.54]}}
    - {group: LVIO, method: ADM-Fusion, values: {"05": [2.30, 0.41], "07": [1.93, 0.28], "10": [2.87, 0.32], overall: [2.36, 0.33]}}

lio_ate:                   # Table II: ATE (m) on CARLA-Loc Map05, LiDAR-IMU; aligned = the paper's `*`
  columns: [static, dynamic, avg]
  rows:
    - {group: LIO, method: ALOAM,      aligned: false, values: {static: 4.53, dynamic: 93.64, avg: 49.08}}
    - {group: LIO, method: FASTLIO2,   aligned: false, values: {static: 2.36, dynamic: 2.70,  avg: 2.53}}
    - {group: LIO, method: A2DO,       aligned: false, values: {static: 2.88, dynamic: 4.06,  avg: 3.47}}
    - {group: LIO, method: ADM-Fusion, aligned: false, values: {static: 4.67, dynamic: 4.95,  avg: 4.81}}
    - {group: LIO, method: ADM-Fusion, aligned: true,  values: {static: 4.08, dynamic: 3.22,  avg: 3.65}}

carla_ate:                 # Table III: ATE (m) on CARLA-Loc Town05 per condition
  columns: [CN(S), FN(S), RN(S), CN(D), FN(D), RN(D), avg]
  rows:
    - {group: VIO,  method: ORB3-SVIO, aligned: false, values: {CN(S): 3.24, FN(S): 23.52, RN(S): 18.03, CN(D): 2.29, FN(D): 555.48, RN(D): 425.74, avg: 171.38}}
    - {group: VIO,  method: VINS-SVIO, aligned: false, values: {CN(S): 4.03, FN(S): fail, RN(S): fail, CN(D): 3.97, FN(D): fail, RN(D): 6.76, avg: null}}
    - {group: VIO,  method: A2DO(ResNet34), aligned: false, values: {CN(S): 2.23, FN(S): 2.21, RN(S): 4.42, CN(D): 3.04, FN(D): 1.96, RN(D): 3.55, avg: 2.90}}
    - {group: VIO,  method: ADM-Fusion(ResNet18), aligned: false, values: {CN(S): 3.21, FN(S): 3.91, RN(S): 3.24, CN(D): 2.84, FN(D): 4.44, RN(D): 3.21, avg: 3.48}}
    - {group: VIO,  method: ADM-Fusion(ResNet34), aligned: false, values: {CN(S): 2.02, FN(S): 1.76, RN(S): 3.98, CN(D): 1.46, FN(D): 1.69, RN(D): 3.75, avg: 2.44}}
    - {group: VIO,  method: ADM-Fusion(ResNet34), aligned: true,  values: {CN(S): 1.34, FN(S): 1.41, RN(S): 2.42, CN(D): 1.09, FN(D): 1.27, RN(D): 2.19, avg: 1.62}}
    - {group: LVIO, method: A2DO,       aligned: false, values: {CN(S): 0.34, FN(S): 0.34, RN(S): 0.65, CN(D): 0.94, FN(D): 0.77, RN(D): 1.91, avg: 0.82}}
    - {group: LVIO, method: ADM-Fusion, aligned: false, values: {CN(S): 2.49, FN(S): 2.13, RN(S): 2.77, CN(D): 3.55, FN(D): 2.21, RN(D): 3.03, avg: 2.69}}
    - {group: LVIO, method: ADM-Fusion, aligned: true,  values: {CN(S): 1.45, FN(S): 1.58, RN(S): 2.54, CN(D): 1.19, FN(D): 1.32, RN(D): 2.58, avg: 1.77}}

rpe:                       # Table IV: RPE RMSE on Town05, ADM-Fusion LVIO vs RLVIO (consecutive frames)
  columns: [CN(S), CN(D), FN(S), FN(D), RN(S), RN(D), avg]
  rows:
    - {group: LVIO,  method: ADM-Fusion, metric: rpe_t_mm,  values: {CN(S): 20.53, CN(D): 22.75, FN(S): 27.58, FN(D): 28.78, RN(S): 32.20, RN(D): 29.77, avg: 26.93}}
    - {group: LVIO,  method: ADM-Fusion, metric: rpe_r_deg, values: {CN(S): 0.025, CN(D): 0.025, FN(S): 0.026, FN(D): 0.026, RN(S): 0.025, RN(D): 0.026, avg: 0.025}}
    - {group: RLVIO, method: ADM-Fusion, metric: rpe_t_mm,  values: {CN(S): 9.15, CN(D): 9.56, FN(S): 9.29, FN(D): 9.67, RN(S): 9.91, RN(D): 9.87, avg: 9.57}}
    - {group: RLVIO, method: ADM-Fusion, metric: rpe_r_deg, values: {CN(S): 0.029, CN(D): 0.029, FN(S): 0.031, FN(D): 0.030, RN(S): 0.030, RN(D): 0.029, avg: 0.030}}

ablation:                  # Table V: KITTI-style drift on CARLA-Loc Town05, LiDAR-IMU
  columns: [static, dynamic, overall]
  rows:
    - {group: ASMoE Router,    method: Graph Attention Network,      values: {static: [6.28, 1.77], dynamic: [6.21, 1.82], overall: [6.25, 1.79]}}
    - {group: ASMoE Router,    method: Per-Sensor Feature Attention, values: {static: [3.01, 1.17], dynamic: [3.11, 1.17], overall: [3.06, 1.17]}}
    - {group: ASMoE Router,    method: Uncertainty-based,            values: {static: [2.88, 0.64], dynamic: [3.13, 0.65], overall: [3.01, 0.65]}}
    - {group: ASMoE Router,    method: NN w Attention,               values: {static: [2.76, 0.77], dynamic: [2.67, 0.81], overall: [2.72, 0.79]}}
    - {group: ASMoE Router,    method: Neural Network (NN),          values: {static: [2.61, 0.72], dynamic: [2.42, 0.72], overall: [2.52, 0.72]}}
    - {group: ASMoE Router,    method: Per-Sensor Attention,         values: {static: [2.82, 0.54], dynamic: [2.46, 0.70], overall: [2.64, 0.62]}}
    - {group: Temporal Module, method: Pre-Mamba w Post-GRU,         values: {static: [3.47, 0.72], dynamic: [3.43, 0.75], overall: [3.45, 0.74]}}
    - {group: Temporal Module, method: Pre-Mamba w/o Post-GRU,       values: {static: [2.61, 0.72], dynamic: [2.42, 0.72], overall: [2.52, 0.72]}}
    - {group: Temporal Module, method: Pre-GRU w/o Post-GRU,         values: {static: [3.86, 1.46], dynamic: [3.95, 1.54], overall: [3.91, 1.5]}}
    - {group: Balance Loss,    method: ADM-Fusion w/o Balance Loss,  values: {static: [3.7, 0.89],  dynamic: [2.89, 0.93], overall: [3.29, 0.91]}}
    - {group: Balance Loss,    method: ADM-Fusion w Balance Loss,    values: {static: [2.82, 0.54], dynamic: [2.46, 0.70], overall: [2.64, 0.62]}}
