//! DOP853: the explicit Runge–Kutta method of order 8 of Dormand and Prince with the error
//! estimator of order 5 (and 3) and the continuous extension of order 7 of Hairer, Nørsett,
//! Wanner (Solving ODEs I, II.10; their code DOP853). The tableau below is the published one.
//!
//! Order 8 because between switching events (contact entry and exit, the kinks of the contact
//! function, which are located) the right-hand side of the mesh is smooth, and at the
//! tolerances the mesh needs (a local error of 1e-8 µm and below) a high order takes far
//! longer steps (docs/NUMERICS.md, "The method"). Its state across communication steps: state, FSAL stage, step size and
//! the dense output of the last step; no allocation.

// The coefficients are written with the digits of the published tableau.
#![allow(clippy::excessive_precision)]

use super::integrator::{DIM, DenseStep, State, StepError, System, Tolerance};
use serde::{Deserialize, Serialize};

// Nodes c_i.
const C2: f64 = 0.526_001_519_587_677_3e-1;
const C3: f64 = 0.789_002_279_381_516e-1;
const C4: f64 = 0.118_350_341_907_227_4;
const C5: f64 = 0.281_649_658_092_772_6;
const C6: f64 = 1.0 / 3.0;
const C7: f64 = 0.25;
const C8: f64 = 4.0 / 13.0;
const C9: f64 = 127.0 / 195.0;
const C10: f64 = 0.6;
const C11: f64 = 6.0 / 7.0;
const C14: f64 = 0.1;
const C15: f64 = 0.2;
const C16: f64 = 7.0 / 9.0;

// Coupling coefficients a_ij (rows 2..12 of the method, 14..16 of the continuous extension).
const A21: f64 = 5.260_015_195_876_773e-2;
const A31: f64 = 1.972_505_698_453_79e-2;
const A32: f64 = 5.917_517_095_361_37e-2;
const A41: f64 = 2.958_758_547_680_685e-2;
const A43: f64 = 8.876_275_643_042_055e-2;
const A51: f64 = 2.413_651_341_592_667e-1;
const A53: f64 = -8.845_494_793_282_861e-1;
const A54: f64 = 9.248_340_032_617_92e-1;
const A61: f64 = 3.703_703_703_703_703_7e-2;
const A64: f64 = 1.708_286_087_294_738_6e-1;
const A65: f64 = 1.254_676_875_668_224_2e-1;
const A71: f64 = 3.710_937_5e-2;
const A74: f64 = 1.702_522_110_195_440_4e-1;
const A75: f64 = 6.021_653_898_045_596e-2;
const A76: f64 = -1.757_812_5e-2;
const A81: f64 = 3.709_200_011_850_479e-2;
const A84: f64 = 1.703_839_257_122_4e-1;
const A85: f64 = 1.072_620_304_463_732_8e-1;
const A86: f64 = -1.531_943_774_862_440_2e-2;
const A87: f64 = 8.273_789_163_814_023e-3;
const A91: f64 = 6.241_109_587_160_757e-1;
const A94: f64 = -3.360_892_629_446_941_4;
const A95: f64 = -8.682_193_468_417_26e-1;
const A96: f64 = 2.759_209_969_944_671e1;
const A97: f64 = 2.015_406_755_047_789_4e1;
const A98: f64 = -4.348_988_418_106_996e1;
const A101: f64 = 4.776_625_364_382_643_6e-1;
const A104: f64 = -2.488_114_619_971_667_7;
const A105: f64 = -5.902_908_268_368_43e-1;
const A106: f64 = 2.123_005_144_818_119_4e1;
const A107: f64 = 1.527_923_363_288_242_4e1;
const A108: f64 = -3.328_821_096_898_486e1;
const A109: f64 = -2.033_120_170_850_862_6e-2;
const A111: f64 = -9.371_424_300_859_873e-1;
const A114: f64 = 5.186_372_428_844_064;
const A115: f64 = 1.091_437_348_996_729_6;
const A116: f64 = -8.149_787_010_746_926;
const A117: f64 = -1.852_006_565_999_696e1;
const A118: f64 = 2.273_948_709_935_050_5e1;
const A119: f64 = 2.493_605_552_679_652_4;
const A1110: f64 = -3.046_764_471_898_219_6;
const A121: f64 = 2.273_310_147_516_538;
const A124: f64 = -1.053_449_546_673_725e1;
const A125: f64 = -2.000_872_058_224_862_5;
const A126: f64 = -1.795_893_186_311_88e1;
const A127: f64 = 2.794_888_452_941_996e1;
const A128: f64 = -2.858_998_277_135_023_5;
const A129: f64 = -8.872_856_933_530_63;
const A1210: f64 = 1.236_056_717_579_430_3e1;
const A1211: f64 = 6.433_927_460_157_635e-1;
const A141: f64 = 5.616_750_228_304_795_4e-2;
const A147: f64 = 2.535_002_102_166_248e-1;
const A148: f64 = -2.462_390_374_708_025e-1;
const A149: f64 = -1.241_914_232_638_163_7e-1;
const A1410: f64 = 1.532_917_982_787_657e-1;
const A1411: f64 = 8.201_052_295_634_69e-3;
const A1412: f64 = 7.567_897_660_545_7e-3;
const A1413: f64 = -8.298e-3;
const A151: f64 = 3.183_464_816_350_214e-2;
const A156: f64 = 2.830_090_967_236_677_6e-2;
const A157: f64 = 5.354_198_830_743_856_6e-2;
const A158: f64 = -5.492_374_857_139_099e-2;
const A1511: f64 = -1.083_473_286_972_493_2e-4;
const A1512: f64 = 3.825_710_908_356_584e-4;
const A1513: f64 = -3.404_650_086_874_045_6e-4;
const A1514: f64 = 1.413_124_436_746_325e-1;
const A161: f64 = -4.288_963_015_837_919_4e-1;
const A166: f64 = -4.697_621_415_361_164;
const A167: f64 = 7.683_421_196_062_599;
const A168: f64 = 4.068_989_818_397_11;
const A169: f64 = 3.567_271_874_552_811e-1;
const A1613: f64 = -1.399_024_165_159_014_5e-3;
const A1614: f64 = 2.947_514_789_152_772_4;
const A1615: f64 = -9.150_958_472_179_87;

// Weights of the 8th-order solution.
const B1: f64 = 5.429_373_411_656_876e-2;
const B6: f64 = 4.450_312_892_752_409;
const B7: f64 = 1.891_517_899_314_500_4;
const B8: f64 = -5.801_203_960_010_585;
const B9: f64 = 3.111_643_669_578_199e-1;
const B10: f64 = -1.521_609_496_625_160_8e-1;
const B11: f64 = 2.013_654_008_040_303_4e-1;
const B12: f64 = 4.471_061_572_777_259e-2;

// Error estimators: 3rd order (BHH, against stages 1, 9, 12) and 5th order (ER).
const BHH1: f64 = 0.244_094_488_188_976_4;
const BHH2: f64 = 0.733_846_688_281_611_9;
const BHH3: f64 = 0.220_588_235_294_117_64e-1;
const ER1: f64 = 0.131_200_449_941_948_8e-1;
const ER6: f64 = -0.122_515_644_637_620_44e1;
const ER7: f64 = -0.495_758_949_657_250_2;
const ER8: f64 = 0.166_437_718_245_498_65e1;
const ER9: f64 = -0.350_328_848_749_973_7;
const ER10: f64 = 0.334_179_118_713_017_5;
const ER11: f64 = 0.819_232_064_851_157_1e-1;
const ER12: f64 = -0.223_553_078_638_862_95e-1;

// Continuous extension: rows 4..7 of Hairer's d coefficients, on the stages 1, 6..16.
const D4: [f64; 12] = [
    -0.842_893_827_610_901_3e1,
    0.566_714_953_519_377_8,
    -0.306_894_994_594_989_17e1,
    0.238_466_765_651_206_98e1,
    0.211_703_458_244_502_83e1,
    -0.871_391_583_777_973e0,
    0.224_043_743_026_078_83e1,
    0.631_578_778_769_468_8,
    -0.889_903_364_513_333_1e-1,
    0.181_485_055_208_547_27e2,
    -0.919_463_239_247_835_5e1,
    -0.443_603_638_759_489_4e1,
];
const D5: [f64; 12] = [
    0.104_275_086_425_791_35e2,
    0.242_283_491_775_258_18e3,
    0.165_200_451_717_270_28e3,
    -0.374_546_754_722_690_2e3,
    -0.221_136_668_531_253_06e2,
    0.773_343_266_847_226_4e1,
    -0.306_740_847_310_893_98e2,
    -0.933_213_052_643_022_8e1,
    0.156_972_381_217_708_44e2,
    -0.311_394_032_195_651_78e2,
    -0.935_292_435_884_447_8e1,
    0.358_168_414_863_940_84e2,
];
const D6: [f64; 12] = [
    0.199_850_532_420_024_34e2,
    -0.387_037_308_749_351_77e3,
    -0.189_178_138_195_167_57e3,
    0.527_808_159_205_423_6e3,
    -0.115_739_025_399_596_3e2,
    0.688_123_269_469_63e1,
    -0.100_060_509_669_108_38e1,
    0.777_713_779_805_344_3,
    -0.277_820_575_235_350_84e1,
    -0.601_966_952_312_641_2e2,
    0.843_204_055_066_771_6e2,
    0.119_922_911_361_827_9e2,
];
const D7: [f64; 12] = [
    -0.256_939_334_627_037_5e2,
    -0.154_189_748_690_236_43e3,
    -0.231_529_379_176_045_5e3,
    0.357_639_117_910_614_1e3,
    0.934_053_241_836_243_1e2,
    -0.374_583_231_364_516_33e2,
    0.104_099_649_508_962_3e3,
    0.298_402_934_266_605_03e2,
    -0.435_334_565_900_111_4e2,
    0.963_245_539_591_882_8e2,
    -0.391_772_616_756_154_4e2,
    -0.149_726_836_257_985_63e3,
];

/// Step-size control (Hairer–Wanner's DOP853): h_new = h · 0.9 · err^(−1/8), limited to a
/// factor 1/3…6, and no growth on the step right after a rejection.
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.333;
const FAC_MAX: f64 = 6.0;

/// Integrator state carried across communication steps.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Dop853 {
    /// Current time, s.
    pub t: f64,
    /// Current state.
    pub y: State,
    /// Derivative at (t, y) (first stage of the next step), if known.
    pub k1: Option<State>,
    /// Proposed next step size, s.
    pub h: f64,
    /// Largest step size, s.
    pub h_max: f64,
    /// Tolerances.
    pub tol: Tolerance,
    /// Accepted steps so far.
    pub accepted: u64,
    /// Rejected steps so far.
    pub rejected: u64,
    /// The last trial step was rejected: the next accepted step may not grow.
    pub last_rejected: bool,
}

impl Dop853 {
    /// Starts at (t, y) with a first trial step h0 (s).
    pub fn new(t: f64, y: State, h0: f64, h_max: f64, tol: Tolerance) -> Self {
        Self {
            t,
            y,
            k1: None,
            h: h0.min(h_max),
            h_max,
            tol,
            accepted: 0,
            rejected: 0,
            last_rejected: false,
        }
    }

    /// Restarts from (t, y), keeping the step size (used when inputs change).
    pub fn restart(&mut self, t: f64, y: State) {
        self.t = t;
        self.y = y;
        self.k1 = None;
    }

    /// Error norm of Hairer–Wanner's DOP853: the 5th-order estimate, damped by the
    /// 3rd-order one where that is much larger (‖e5‖² / √(‖e5‖² + 0.01 ‖e3‖²)) · h, both
    /// scaled per component by atol_i + rtol · max(|y0_i|, |y1_i|).
    fn error_norm(&self, h: f64, y0: &State, y1: &State, e3: &State, e5: &State) -> f64 {
        let (mut s3, mut s5) = (0.0, 0.0);
        for i in 0..DIM {
            let sc = self.tol.atol[i] + self.tol.rtol * y0[i].abs().max(y1[i].abs());
            s3 += (e3[i] / sc) * (e3[i] / sc);
            s5 += (e5[i] / sc) * (e5[i] / sc);
        }
        let deno = s5 + 0.01 * s3;
        let deno = if deno > 0.0 { deno } else { 1.0 };
        h.abs() * s5 * (1.0 / (DIM as f64 * deno)).sqrt()
    }

    /// Takes one accepted step, no longer than `h_limit` (s), and returns its dense output
    /// (order 7). Every trial step (accepted or rejected) takes one unit of `budget`; an
    /// exhausted budget ends the call with `StepError::WorkLimit` (its `steps` and `h` filled
    /// by the caller).
    pub fn step(
        &mut self,
        sys: &impl System,
        h_limit: f64,
        budget: &mut u64,
    ) -> Result<DenseStep, StepError> {
        let k1 = match self.k1 {
            Some(k) => k,
            None => sys.derivative(self.t, &self.y),
        };
        let (t, y) = (self.t, self.y);
        loop {
            let h = self.h.min(h_limit).min(self.h_max);
            if h.is_nan() || h <= 1e-14 * t.abs().max(1e-3) {
                return Err(StepError::StepSizeTooSmall(t));
            }
            if *budget == 0 {
                return Err(StepError::WorkLimit {
                    t,
                    steps: 0,
                    h: 0.0,
                });
            }
            *budget -= 1;
            let f = |c: f64, dy: State| sys.derivative(t + c * h, &(y + dy * h));
            let k2 = f(C2, k1 * A21);
            let k3 = f(C3, k1 * A31 + k2 * A32);
            let k4 = f(C4, k1 * A41 + k3 * A43);
            let k5 = f(C5, k1 * A51 + k3 * A53 + k4 * A54);
            let k6 = f(C6, k1 * A61 + k4 * A64 + k5 * A65);
            let k7 = f(C7, k1 * A71 + k4 * A74 + k5 * A75 + k6 * A76);
            let k8 = f(C8, k1 * A81 + k4 * A84 + k5 * A85 + k6 * A86 + k7 * A87);
            let k9 = f(
                C9,
                k1 * A91 + k4 * A94 + k5 * A95 + k6 * A96 + k7 * A97 + k8 * A98,
            );
            let k10 = f(
                C10,
                k1 * A101 + k4 * A104 + k5 * A105 + k6 * A106 + k7 * A107 + k8 * A108 + k9 * A109,
            );
            let k11 = f(
                C11,
                k1 * A111
                    + k4 * A114
                    + k5 * A115
                    + k6 * A116
                    + k7 * A117
                    + k8 * A118
                    + k9 * A119
                    + k10 * A1110,
            );
            let k12 = f(
                1.0,
                k1 * A121
                    + k4 * A124
                    + k5 * A125
                    + k6 * A126
                    + k7 * A127
                    + k8 * A128
                    + k9 * A129
                    + k10 * A1210
                    + k11 * A1211,
            );
            let incr =
                k1 * B1 + k6 * B6 + k7 * B7 + k8 * B8 + k9 * B9 + k10 * B10 + k11 * B11 + k12 * B12;
            let y1 = y + incr * h;
            let e3 = incr - k1 * BHH1 - k9 * BHH2 - k12 * BHH3;
            let e5 = k1 * ER1
                + k6 * ER6
                + k7 * ER7
                + k8 * ER8
                + k9 * ER9
                + k10 * ER10
                + k11 * ER11
                + k12 * ER12;
            let en = self.error_norm(h, &y, &y1, &e3, &e5);
            if !(en.is_finite() && y1.iter().all(|v| v.is_finite())) {
                // Counted against the work budget of the call, not over the instance's life.
                self.rejected += 1;
                self.last_rejected = true;
                self.h = h * 0.1;
                continue;
            }
            // err^(1/8) as three square roots (the same number, without a libm call).
            let fac_err = en.sqrt().sqrt().sqrt();
            if en <= 1.0 {
                let k13 = sys.derivative(t + h, &y1);
                if !k13.iter().all(|v| v.is_finite()) {
                    self.rejected += 1;
                    self.last_rejected = true;
                    self.h = h * 0.1;
                    continue;
                }
                let fac = if en > 0.0 {
                    (SAFETY / fac_err).clamp(FAC_MIN, FAC_MAX)
                } else {
                    FAC_MAX
                };
                let fac = if self.last_rejected {
                    fac.min(1.0)
                } else {
                    fac
                };
                let h_new = h * fac;
                self.last_rejected = false;
                // A step shortened only to meet h_limit keeps the controller's proposal.
                self.h = if h < self.h { self.h.max(h_new) } else { h_new };
                self.h = self.h.min(self.h_max);
                // Continuous extension: three more stages.
                let k14 = f(
                    C14,
                    k1 * A141
                        + k7 * A147
                        + k8 * A148
                        + k9 * A149
                        + k10 * A1410
                        + k11 * A1411
                        + k12 * A1412
                        + k13 * A1413,
                );
                let k15 = f(
                    C15,
                    k1 * A151
                        + k6 * A156
                        + k7 * A157
                        + k8 * A158
                        + k11 * A1511
                        + k12 * A1512
                        + k13 * A1513
                        + k14 * A1514,
                );
                let k16 = f(
                    C16,
                    k1 * A161
                        + k6 * A166
                        + k7 * A167
                        + k8 * A168
                        + k9 * A169
                        + k13 * A1613
                        + k14 * A1614
                        + k15 * A1615,
                );
                let stages = [k1, k6, k7, k8, k9, k10, k11, k12, k13, k14, k15, k16];
                let row = |d: &[f64; 12]| {
                    stages
                        .iter()
                        .zip(d)
                        .fold(State::zeros(), |acc, (k, c)| acc + k * *c)
                        * h
                };
                let r2 = y1 - y;
                let r3 = k1 * h - r2;
                let r4 = r2 - k13 * h - r3;
                let r = [y, r2, r3, r4, row(&D4), row(&D5), row(&D6), row(&D7)];
                self.t = t + h;
                self.y = y1;
                self.k1 = Some(k13);
                self.accepted += 1;
                return Ok(DenseStep {
                    t0: t,
                    h,
                    r,
                    t_end: t + h,
                });
            }
            self.rejected += 1;
            self.last_rejected = true;
            let fac = (SAFETY / fac_err).clamp(FAC_MIN, 1.0);
            self.h = h * if fac.is_finite() { fac } else { FAC_MIN };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Undamped oscillator in the first two components, free rotation in the others.
    struct Osc(f64);
    impl System for Osc {
        fn derivative(&self, _t: f64, y: &State) -> State {
            State::new(y[1], -self.0 * self.0 * y[0], y[3], 0.0)
        }
    }

    #[test]
    fn oscillator_against_closed_form_dense_output_and_its_derivative() {
        let w = 7.0;
        let tol = Tolerance {
            rtol: 1e-10,
            atol: [1e-12; DIM],
        };
        let mut ig = Dop853::new(0.0, State::new(1.0, 0.0, 0.0, 1.0), 1e-3, 1.0, tol);
        let sys = Osc(w);
        let t_end = 3.0;
        let (mut worst, mut worst_d): (f64, f64) = (0.0, 0.0);
        let mut budget = u64::MAX;
        while ig.t < t_end {
            let d = ig.step(&sys, t_end - ig.t, &mut budget).unwrap();
            for th in [0.1, 0.37, 0.5, 0.83] {
                let tm = d.t0 + th * d.h;
                let (u, du) = d.eval_with_derivative(tm);
                worst = worst.max((u[0] - (w * tm).cos()).abs());
                worst_d = worst_d.max((du[1] + w * w * (w * tm).cos()).abs() / (w * w));
            }
            // Exact at the ends: the step's state and the stages there.
            // (θ = (t − t0)/h rounds: y1 to a few rounding units.)
            assert!((d.eval(d.t0 + d.h) - ig.y).norm() <= 1e-14 * ig.y.norm());
            assert!((d.derivative(d.t0 + d.h) - ig.k1.unwrap()).norm() <= 1e-12 * w * w);
        }
        assert!((ig.y[0] - (w * t_end).cos()).abs() < 1e-9, "{}", ig.y[0]);
        assert!((ig.y[2] - t_end).abs() < 1e-12);
        eprintln!("steps {} worst {worst} worst_d {worst_d}", ig.accepted);
        assert!(worst < 1e-9, "dense output error {worst}");
        assert!(worst_d < 1e-8, "dense derivative error {worst_d}");
        // Order 8: few steps at this tolerance.
        assert!(ig.accepted < 150, "{} steps", ig.accepted);
    }

    /// Halving the step of a fixed-step run divides the error by about 2^8.
    #[test]
    fn the_method_has_order_eight() {
        let w = 3.0;
        let run = |n: usize| {
            let tol = Tolerance {
                rtol: 1.0,
                atol: [1e9; DIM],
            };
            let h = 2.0 / n as f64;
            let mut ig = Dop853::new(0.0, State::new(1.0, 0.0, 0.0, 1.0), h, h, tol);
            let mut budget = u64::MAX;
            for _ in 0..n {
                ig.step(&Osc(w), f64::INFINITY, &mut budget).unwrap();
            }
            (ig.y[0] - (2.0 * w).cos()).abs()
        };
        let (e1, e2) = (run(20), run(40));
        let order = (e1 / e2).log2();
        assert!(
            order > 7.5 && order < 9.5,
            "observed order {order} ({e1}, {e2})"
        );
    }

    #[test]
    fn an_exhausted_budget_is_a_work_limit_and_counts_rejections() {
        let tol = Tolerance {
            rtol: 1e-10,
            atol: [1e-12; DIM],
        };
        let mut ig = Dop853::new(0.0, State::new(1.0, 0.0, 0.0, 1.0), 1.0, 1.0, tol);
        let mut budget = 2;
        let e = ig.step(&Osc(50.0), f64::INFINITY, &mut budget).unwrap_err();
        assert!(matches!(e, StepError::WorkLimit { .. }), "{e:?}");
        assert_eq!(budget, 0);
        assert_eq!(ig.rejected, 2);
        assert_eq!(ig.accepted, 0);
    }
}
