//! The actions on FMU states: taken, restored, and serialized, changed and deserialized.
//!
//! The change of a serialized state is a [`Corruption`] drawn and applied on its own, so
//! that the checksum is recomputed after the change (between [`Corruption::apply`] and the
//! deserialization): the fuzzers test the field checks behind the CRC, not only the CRC
//! (the CRC itself: every single-bit flip in the robustness tests).

use super::context::Seq;
use super::rng::Rng;
use crate::log::{ERR, OK};
use fmi2_shell::sys::*;
use std::ptr;

/// At most this many states are kept (a state taken beyond it is freed at once).
const KEPT: usize = 4;

/// fmi2GetFMUstate into a new state or over the first one kept: always taken; the state
/// keeps the oracle's model as it is now.
pub(crate) fn get_state(s: &mut Seq) {
    let mut st: fmi2FMUstate = ptr::null_mut();
    let reuse = !s.states.is_empty() && s.rng.chance(0.3);
    if reuse {
        st = s.states[0].0;
    }
    // SAFETY: a live instance; st is NULL or a state of it.
    let r = unsafe { (s.api.fmi2GetFMUstate.unwrap())(s.c, &mut st) };
    assert_eq!(r, OK, "{}", s.ctx("get state"));
    if reuse {
        s.states[0].1 = s.m;
    } else if s.states.len() < KEPT {
        s.states.push((st, s.m));
    } else {
        // SAFETY: the state just taken, freed once.
        assert_eq!(
            unsafe { (s.api.fmi2FreeFMUstate.unwrap())(s.c, &mut st) },
            OK
        );
    }
}

/// fmi2SetFMUstate of a state kept (if any): taken; the oracle's model is the state's.
pub(crate) fn set_state(s: &mut Seq) {
    if s.states.is_empty() {
        return;
    }
    let i = s.rng.below(s.states.len());
    // SAFETY: a state of this instance.
    let r = unsafe { (s.api.fmi2SetFMUstate.unwrap())(s.c, s.states[i].0) };
    assert_eq!(r, OK, "{}", s.ctx("set state"));
    s.m = s.states[i].1;
}

/// How a serialized state is changed before it is deserialized again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corruption {
    /// Left intact.
    Intact,
    /// One bit flipped.
    BitFlip,
    /// One to eight bytes changed (perhaps the same one twice).
    Bytes,
    /// Cut short.
    Truncated,
}

impl Corruption {
    /// One of the four, equally likely.
    pub fn draw(rng: &mut Rng) -> Corruption {
        match rng.below(4) {
            0 => Corruption::Intact,
            1 => Corruption::BitFlip,
            2 => Corruption::Bytes,
            _ => Corruption::Truncated,
        }
    }

    /// Changes `buf` (not empty) as drawn, the positions and values from `rng`.
    pub fn apply(self, buf: &mut Vec<u8>, rng: &mut Rng) {
        let n = buf.len();
        match self {
            Corruption::Intact => {}
            Corruption::BitFlip => {
                let bit = rng.below(n * 8);
                buf[bit / 8] ^= 1 << (bit % 8);
            }
            Corruption::Bytes => {
                for _ in 0..1 + rng.below(8) {
                    let at = rng.below(n);
                    buf[at] ^= rng.next() as u8 | 1;
                }
            }
            Corruption::Truncated => buf.truncate(rng.below(n)),
        }
    }
}

/// A state kept (if any) serialized, changed or not, and deserialized: a changed one is
/// refused with no state created; the intact one restores (and the oracle's model is the
/// state's).
pub(crate) fn serialize_state(s: &mut Seq) {
    if s.states.is_empty() {
        return;
    }
    let i = s.rng.below(s.states.len());
    let st = s.states[i].0;
    // SAFETY: a live instance and a state of it.
    let (r, n) = unsafe { s.api.serialized_size(s.c, st) };
    assert_eq!(r, OK);
    // SAFETY: as above.
    let (r, mut buf) = unsafe { s.api.serialize(s.c, st, n) };
    assert_eq!(r, OK, "{}", s.ctx("serialize"));
    let corruption = Corruption::draw(&mut s.rng);
    corruption.apply(&mut buf, &mut s.rng);
    // The checksum made to match the change: what is refused now is refused by the field
    // checks behind it (a cut state still fails its length field).
    recompute_crc(&mut buf);
    // SAFETY: as above.
    let (r, intact) = unsafe { s.api.serialize(s.c, st, n) };
    assert_eq!(r, OK);
    let changed = buf != intact;
    // SAFETY: a live instance.
    let (r, mut st) = unsafe { s.api.deserialize(s.c, &buf) };
    if changed {
        // A changed state that passes every field check holds what a state of this instance
        // could hold (e.g. a flipped low bit of a speed); it must serialize back to the very
        // bytes given, and is freed without being set (the oracle cannot follow it).
        // Anything else is refused with no state created.
        if r == OK {
            s.stats.changed_states_accepted += 1;
            // SAFETY: the state just deserialized, serialized and freed once.
            unsafe {
                let (r2, m) = s.api.serialized_size(s.c, st);
                assert_eq!(r2, OK);
                let (r2, again) = s.api.serialize(s.c, st, m);
                assert_eq!(r2, OK);
                assert_eq!(
                    again,
                    buf,
                    "{}",
                    s.ctx(&format!(
                        "changed state {corruption:?} taken but not as given"
                    ))
                );
                assert_eq!((s.api.fmi2FreeFMUstate.unwrap())(s.c, &mut st), OK);
            }
            return;
        }
        assert_eq!(
            r,
            ERR,
            "{}",
            s.ctx(&format!("corrupted state {corruption:?}"))
        );
        assert!(st.is_null());
    } else {
        assert_eq!(r, OK, "{}", s.ctx("deserialize"));
        let saved = s.states[i].1;
        // SAFETY: the state just deserialized, set and freed once.
        unsafe {
            assert_eq!((s.api.fmi2SetFMUstate.unwrap())(s.c, st), OK);
            s.m = saved;
            assert_eq!((s.api.fmi2FreeFMUstate.unwrap())(s.c, &mut st), OK);
        }
    }
}

/// Writes the CRC-32 of everything before the last four bytes into them (the shell's
/// checksum of a serialized state), if there are more than four bytes.
fn recompute_crc(buf: &mut [u8]) {
    let n = buf.len();
    if n > 4 {
        let crc = fmi2_shell::snapshot::crc32(&buf[..n - 4]);
        buf[n - 4..].copy_from_slice(&crc.to_le_bytes());
    }
}
