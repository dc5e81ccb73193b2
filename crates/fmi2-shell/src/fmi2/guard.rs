//! The guard of every call of the FMI 2.0 front end: the panic hook that keeps a panic
//! inside a call off the host's stderr and hands its message to the instance's logger, the
//! access to the instance behind an fmi2Component, and the state-machine check of a call.
//! No panic crosses the C boundary.

use super::ffi::status;
use crate::instance::{Instance, ModelState, Status};
use crate::model::Model;
use fmi_sys::fmi2::{fmi2Component, fmi2Status};
use std::cell::Cell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Mutex, Once, OnceLock};

thread_local! {
    /// Depth of shell calls on this thread (a `const` Cell: no destructor is registered,
    /// so the library stays unloadable).
    static IN_CALL: Cell<u32> = const { Cell::new(0) };
}

/// Identity of the calling thread while it lives: the address of its `IN_CALL` slot.
/// (`std::thread::current()` would register a thread-exit destructor of this library's std
/// with a pthread key, which a thread ending after the library was unloaded then runs in
/// unmapped code: the host crashed with SIGSEGV, found by tests/fuzz_fmi.rs on LocoDrive.)
fn thread_key() -> usize {
    IN_CALL.with(|c| c as *const Cell<u32> as usize)
}

/// Panic messages of shell calls, by thread, waiting to go to the instance's logger.
static PANIC_MESSAGES: Mutex<Vec<(usize, String)>> = Mutex::new(Vec::new());
static HOOK: Once = Once::new();

/// The panic hook that was installed before the shell's.
type Hook = Box<dyn Fn(&std::panic::PanicHookInfo<'_>) + Sync + Send + 'static>;
static PREVIOUS_HOOK: OnceLock<Hook> = OnceLock::new();

/// Installs, once per process, a panic hook that keeps panics inside shell calls off the
/// host's stderr (no message, no backtrace: their message goes to the instance's logger) and
/// hands every other panic to the hook that was there before. The hook is a plain function
/// and the default hook it replaces takes no memory, so nothing is left allocated when the
/// library is unloaded.
fn install_panic_hook() {
    HOOK.call_once(|| {
        let _ = PREVIOUS_HOOK.set(std::panic::take_hook());
        std::panic::set_hook(Box::new(shell_panic_hook));
    });
}

fn shell_panic_hook(info: &std::panic::PanicHookInfo<'_>) {
    if IN_CALL.with(Cell::get) == 0 {
        if let Some(previous) = PREVIOUS_HOOK.get() {
            previous(info);
        }
        return;
    }
    let what = info
        .payload()
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| info.payload().downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "panic".into());
    let at = info
        .location()
        .map(|l| format!(" at {}:{}", l.file(), l.line()))
        .unwrap_or_default();
    if let Ok(mut m) = PANIC_MESSAGES.lock() {
        let id = thread_key();
        m.retain(|(t, _)| *t != id);
        m.push((id, format!("{what}{at}")));
    }
}

/// Frees the model's process-wide resources, from the unload hook that `fmi2_exports!`
/// registers (dlclose and process exit); a panic there is swallowed.
pub fn unload<M: Model>() {
    let _ = catch_unwind(M::unload);
}

/// Runs `f` as a shell call: a panic is caught, printed nowhere, and returned as its
/// message.
pub(crate) fn guarded<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    install_panic_hook();
    IN_CALL.with(|d| d.set(d.get() + 1));
    let r = catch_unwind(AssertUnwindSafe(f));
    IN_CALL.with(|d| d.set(d.get() - 1));
    r.map_err(|_| {
        let id = thread_key();
        PANIC_MESSAGES
            .lock()
            .ok()
            .and_then(|mut m| {
                let i = m.iter().position(|(t, _)| *t == id)?;
                let msg = m.swap_remove(i).1;
                if m.is_empty() {
                    *m = Vec::new(); // free the buffer: nothing stays allocated
                }
                Some(msg)
            })
            .unwrap_or_else(|| "panic".into())
    })
}

/// Runs `f` on the instance behind `c`, catching panics: the instance goes to the Error
/// state and the panic's message to its logger.
pub fn with_instance<M: Model>(
    c: fmi2Component,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> fmi2Status {
    if c.is_null() {
        return status(Status::Error);
    }
    // SAFETY: a non-null fmi2Component is a pointer this library returned from
    // fmi2Instantiate (Box<Instance>::into_raw) and that fmi2FreeInstance has not freed; the
    // standard forbids concurrent calls on one instance.
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    match guarded(|| f(inst)) {
        Ok(s) => status(s),
        Err(what) => {
            // SAFETY: as above; the closure's borrow ended with the unwind.
            let inst = unsafe { &mut *(c as *mut Instance<M>) };
            inst.data.state = ModelState::Error;
            status(inst.error(&format!("internal error (please report): {what}")))
        }
    }
}

/// The frame of most calls in one place: the instance behind `c` under the panic guard,
/// and `func` refused by the state machine unless the state is in `mask`.
pub fn checked<M: Model>(
    c: fmi2Component,
    func: &str,
    mask: u32,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> fmi2Status {
    with_instance::<M>(c, |inst| match inst.check_state(func, mask) {
        Ok(()) => f(inst),
        Err(s) => s,
    })
}
