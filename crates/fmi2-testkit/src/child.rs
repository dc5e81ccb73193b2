//! The end of a child test process that checks where panics go: a panic of the host itself
//! (outside every FMI call), which the host's own hook must see, and a line on stdout that
//! tells the parent the child got there.

/// Panics in the host with `message` (caught), then prints `done`.
pub fn host_panic_then(message: &str, done: &str) {
    let r = std::panic::catch_unwind(|| panic!("{message}"));
    assert!(r.is_err());
    println!("{done}");
}
