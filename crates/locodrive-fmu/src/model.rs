//! LocoDrive as a model of the generic FMI shell (`fmi2_shell::model::Model`): the inputs
//! to the port motion between communication points, the drive's verdicts (`locodrive::limits`)
//! to warnings and step failures, and the drive's quantities (`locodrive::ledger`) to the
//! outputs (docs/LOCODRIVE.md, "The FMU").

pub use crate::variables::LocoDrive;

use crate::params::{check_restored_params, params_from_values, tuned};
use crate::variables::{GUID, Values, idx, slot};
use fmi2_shell::model::{InputRamps, Model, StepFailure};
use locodrive::envelope::{check_port, outside, speeds_outside};
use locodrive::limits::{Limits, advice, blow_up};
use locodrive::{Drive, Ports};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The running FMU: the drive, the port motion at the drive's time and what the shell's
/// input store has been turned into. Serialized in FMU states (field order is the format).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocoSim {
    /// Drive state, parameters and time.
    pub drive: Drive,
    /// Port motion at `drive.time`: the last set values, the angles advanced with the speeds.
    pub ports: Ports,
    /// Accelerations of the speed inputs (their fmi2SetRealInputDerivatives), rad/s².
    pub accel: [f64; 2],
    /// (value, time set) of phi1 and phi2 as last taken from the input store.
    pub angles_taken: [(f64, f64); 2],
    /// Largest communication step already warned of, s (0: none).
    pub warned_h: f64,
    /// Port angles phi1, phi2 at initialization, rad: the travel since then tells a swapped
    /// or mis-signed coupling (`coupling::contradiction`).
    pub ports_at_start: [f64; 2],
    /// The port motion was warned of as contradicting a traction gear (once per run).
    pub coupling_warned: bool,
}

impl LocoSim {
    /// The motor shaft twist φ_m − φ1 and the quill shaft twist φ2 − φ_w, rad.
    pub fn twists(&self) -> (f64, f64) {
        self.drive.twists(&self.ports)
    }
}

/// A step failure that a smaller step cannot mend.
fn fatal(message: String) -> StepFailure {
    StepFailure {
        message,
        recoverable: false,
    }
}

impl Model for LocoDrive {
    const NAME: &'static str = "LocoDrive";
    const GUID: &'static str = GUID;
    const STATE_MAGIC: [u8; 8] = *b"LOCODRIV";
    /// Bumped with every change of the layout (docs/DECISIONS.md).
    const STATE_FORMAT_VERSION: u32 = 2;
    type Sim = LocoSim;

    fn check_parameters(values: &Values) -> Result<(), String> {
        params_from_values(values).map(|_| ())
    }

    fn initialize(start_time: f64, u: InputRamps<'_, Self>) -> Result<LocoSim, String> {
        let p = params_from_values(u.values)?;
        let t = start_time;
        let ports = Ports {
            phi1: u.at(idx::phi1, slot::phi1, t),
            w1: u.at(idx::w1, slot::w1, t),
            phi2: u.at(idx::phi2, slot::phi2, t),
            w2: u.at(idx::w2, slot::w2, t),
        };
        let drive = Drive::new(p, t, ports)?;
        Ok(LocoSim {
            drive,
            ports,
            accel: [u.slope[slot::w1], u.slope[slot::w2]],
            angles_taken: [
                (u.values.get(idx::phi1), u.set_at[slot::phi1]),
                (u.values.get(idx::phi2), u.set_at[slot::phi2]),
            ],
            warned_h: 0.0,
            ports_at_start: [ports.phi1, ports.phi2],
            coupling_warned: false,
        })
    }

    fn accept(sim: &LocoSim) -> Result<Option<String>, String> {
        match speeds_outside(&sim.drive) {
            Some(why) => Err(format!(
                "the drive would start outside LocoDrive's validity envelope: {why}"
            )),
            None => Ok(None),
        }
    }

    fn initialized_message(sim: &LocoSim) -> Option<String> {
        let l = Limits::of(&sim.drive.params);
        Some(format!(
            "initialized: omega_ms = {:.1} rad/s ({:.2} Hz), omega_q = {:.1} rad/s ({:.2} Hz), recommended communication step h_max = {:.3e} s, warning above {:.3e} s",
            l.omega_ms,
            l.omega_ms / (2.0 * PI),
            l.omega_q,
            l.omega_q / (2.0 * PI),
            l.h_max,
            l.h_warn
        ))
    }

    fn time(sim: &LocoSim) -> f64 {
        sim.drive.time
    }

    fn check_input(var: usize, value: f64) -> Result<(), String> {
        check_port(crate::variables::VARIABLES[var].name, value)
    }

    fn set_inputs(sim: &mut LocoSim, u: InputRamps<'_, Self>) {
        let t = sim.drive.time;
        // Speeds: FMI semantics (held, or ramped with their derivative).
        sim.ports.w1 = u.at(idx::w1, slot::w1, t);
        sim.ports.w2 = u.at(idx::w2, slot::w2, t);
        sim.accel = [u.slope[slot::w1], u.slope[slot::w2]];
        // Angles: a newly set value is taken; otherwise the angle keeps following its speed
        // (a held angle under a running gear would wind the shaft up). Only a changed value
        // counts as set: fmi2SetRealInputDerivatives of an angle moves its reference time
        // but not its value, and taking it then would put the port back to the angle last
        // set (found by tests/fuzz_fmi.rs: a slope of 0 for phi1 at t = 0.5 s twisted the
        // motor shaft by w1 · 0.5 s = 30 rad).
        let angles = [(idx::phi1, slot::phi1), (idx::phi2, slot::phi2)];
        for (k, (var, slot)) in angles.into_iter().enumerate() {
            let now = (u.values.get(var), u.set_at[slot]);
            if now.0 != sim.angles_taken[k].0 {
                let phi = u.at(var, slot, t);
                if k == 0 {
                    sim.ports.phi1 = phi;
                } else {
                    sim.ports.phi2 = phi;
                }
                sim.angles_taken[k] = now;
            }
        }
        sim.drive.params.control = tuned(sim.drive.params.control, u.values);
    }

    fn step_warning(sim: &mut LocoSim, h: f64) -> Option<String> {
        let step = Limits::of(&sim.drive.params).step_warning(h, sim.warned_h);
        if step.is_some() {
            sim.warned_h = h;
        }
        let coupling = if sim.coupling_warned {
            None
        } else {
            crate::coupling::contradiction(
                [sim.ports.phi1, sim.ports.phi2],
                sim.ports_at_start,
                sim.drive.time,
            )
        };
        sim.coupling_warned |= coupling.is_some();
        match (step, coupling) {
            (Some(a), Some(b)) => Some(format!("{a}; {b}")),
            (a, b) => a.or(b),
        }
    }

    fn do_step(sim: &mut LocoSim, h: f64) -> Result<(), StepFailure> {
        sim.drive
            .params
            .validate()
            .map_err(|e| fatal(format!("tunable parameter: {e}")))?;
        Limits::check_work(&sim.drive, h).map_err(|message| StepFailure {
            message,
            recoverable: true,
        })?;
        let before = sim.clone();
        sim.drive.step_accelerated(h, sim.ports, sim.accel);
        sim.ports = sim.ports.accelerated(h, sim.accel);
        if let Some(why) = blow_up(&sim.drive, &sim.ports, h) {
            *sim = before;
            return Err(fatal(why));
        }
        if let Some(why) = outside(&sim.drive, &sim.ports) {
            let t = before.drive.time;
            *sim = before;
            return Err(fatal(format!(
                "{why} after the step: outside LocoDrive's validity envelope (docs/LOCODRIVE.md, \"The FMU\"); {}; the values of t = {} s stay readable",
                advice(&sim.drive, h),
                fmi2_shell::fmt::short(t)
            )));
        }
        Ok(())
    }

    fn write_outputs(sim: &LocoSim, values: &mut Values) {
        let d = &sim.drive;
        let p = &d.params;
        let s = &d.state;
        let g = sim.ports;
        let tq = d.torques(&g);
        let c = d.contact(s);
        let (tw_ms, tw_q) = sim.twists();
        let l = Limits::of(p);
        for (i, x) in [
            (idx::T1, tq.t1),
            (idx::T2, tq.t2),
            (idx::w_m, s.w_m),
            (idx::w_w, s.w_w),
            (idx::v, s.v),
            (idx::F_x, c.f_x),
            (idx::T_m, c.t_m),
            (idx::E_motor, s.work_motor),
            (idx::E_kin, d.kinetic_energy()),
            (idx::E_strain, d.strain_energy(&g)),
            (idx::E_damp, s.diss_shafts),
            (idx::E_creep, s.diss_creep),
            (idx::E_resist, s.work_resistance),
            (idx::twist_ms, tw_ms),
            (idx::twist_q, tw_q),
            (idx::creepage, c.creepage),
            (idx::x, s.x),
            (idx::omega_ms, l.omega_ms),
            (idx::omega_q, l.omega_q),
            (idx::h_max, l.h_max),
            (idx::h_warn, l.h_warn),
            (idx::w_base, locodrive::motor::base_speed(p)),
            (idx::F_adhesion, p.mu0 * p.axle_load),
        ] {
            values.set(i, x);
        }
    }

    fn output_derivative(sim: &LocoSim, var: usize) -> Option<f64> {
        let d = &sim.drive;
        let g = sim.ports;
        let r = d.rate(&d.state, &g);
        let (dtw_ms, dtw_q) = d.twist_rates(&g);
        Some(match var {
            idx::T1 => d.torque_rates(&g, sim.accel, &r).0,
            idx::T2 => d.torque_rates(&g, sim.accel, &r).1,
            idx::w_m => r.w_m,
            idx::w_w => r.w_w,
            idx::v => r.v,
            idx::x => r.x,
            idx::E_motor => r.work_motor,
            idx::E_damp => r.diss_shafts,
            idx::E_creep => r.diss_creep,
            idx::E_resist => r.work_resistance,
            idx::E_kin => d.kinetic_energy_rate(&r),
            idx::E_strain => d.strain_energy_rate(&g),
            idx::twist_ms => dtw_ms,
            idx::twist_q => dtw_q,
            idx::F_x => d.contact_rate(&g).f_x,
            idx::T_m => d.contact_rate(&g).t_m,
            idx::creepage => d.contact_rate(&g).creepage,
            _ => return None,
        })
    }

    fn check_restored(values: &Values, sim: &mut LocoSim) -> Result<(), String> {
        // Field by field against the variable values, before the state is taken: every
        // fixed parameter equal, the controller's gains too; the tunable command and set
        // speed (which reach the drive at the next step) inside their declared ranges.
        check_restored_params(values, &sim.drive.params)?;
        let s = &sim.drive.state;
        let fields = [
            ("drive.state.phi_m", s.phi_m),
            ("drive.state.w_m", s.w_m),
            ("drive.state.phi_w", s.phi_w),
            ("drive.state.w_w", s.w_w),
            ("drive.state.x", s.x),
            ("drive.state.v", s.v),
            ("drive.state.e_int", s.e_int),
            ("drive.state.work_motor", s.work_motor),
            ("drive.state.diss_shafts", s.diss_shafts),
            ("drive.state.diss_creep", s.diss_creep),
            ("drive.state.work_resistance", s.work_resistance),
            ("ports.phi1", sim.ports.phi1),
            ("ports.w1", sim.ports.w1),
            ("ports.phi2", sim.ports.phi2),
            ("ports.w2", sim.ports.w2),
            ("accel[0]", sim.accel[0]),
            ("accel[1]", sim.accel[1]),
            ("angles_taken[0]", sim.angles_taken[0].0),
            ("angles_taken[1]", sim.angles_taken[1].0),
            ("warned_h", sim.warned_h),
            ("ports_at_start[0]", sim.ports_at_start[0]),
            ("ports_at_start[1]", sim.ports_at_start[1]),
        ];
        if let Some((name, x)) = fields.iter().find(|(_, x)| !x.is_finite()) {
            return Err(format!("the restored field {name} = {x} is not finite"));
        }
        if sim.warned_h < 0.0 {
            return Err(format!(
                "the restored field warned_h = {} s is negative",
                fmi2_shell::fmt::short(sim.warned_h)
            ));
        }
        // The ports may have left the input range by their ramps (a live instance holds
        // them); the drive's speeds cannot: initialization and every step keep them inside
        // the envelope.
        if let Some(why) = speeds_outside(&sim.drive) {
            return Err(format!("the restored drive state: {why}"));
        }
        Ok(())
    }
}
