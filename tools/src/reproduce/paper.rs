//! What the paper reports (MODEL.md section 4): the figures its claims rest on, as data.

/// The paper's hardware Tables 2, 4, 5: `[payload][joint][metric: RMSE, MAXE][PID, MPD, NRC]`
/// in degrees, payloads as in [`super::study::PAYLOADS`].
pub const PAYLOAD_TABLES: [[[[f64; 3]; 2]; 2]; 3] = [
    [
        [[0.1721, 0.1623, 0.1081], [0.4870, 0.3520, 0.1850]],
        [[0.1496, 0.1344, 0.1041], [0.5875, 0.4840, 0.2730]],
    ],
    [
        [[0.1808, 0.0997, 0.0654], [0.4020, 0.3100, 0.1320]],
        [[0.1875, 0.1635, 0.1284], [0.6011, 0.5830, 0.2890]],
    ],
    [
        [[0.1970, 0.1190, 0.0683], [0.6150, 0.5120, 0.1640]],
        [[0.2405, 0.2106, 0.1326], [1.0100, 1.2700, 0.2940]],
    ],
];

/// The paper's hardware Table 3 (NRC, 0 kg): `[joint][none, Coulomb–viscous, full]` as
/// (RMSE, MAXE) in degrees. The paper has no Stribeck-only column.
pub const FRICTION_TABLE: [[(f64, f64); 3]; 2] = [
    [(0.2331, 0.3518), (0.1723, 0.3480), (0.1081, 0.1850)],
    [(0.2401, 0.4840), (0.1596, 0.4250), (0.1041, 0.2730)],
];

/// The paper's simulated step: steady-state bands (deg) per controller, PID, MPD, NRC.
pub const STEP_BANDS: [(f64, f64); 3] = [(-0.01, 0.02), (-0.008, 0.009), (-0.002, 0.004)];

/// The paper's simulated step: the NRC responds in about this long (s) ...
pub const STEP_TIME_NRC: f64 = 0.6;
/// ... and PID and MPD in more than this (s).
pub const STEP_TIME_OTHERS: f64 = 0.8;
