//! The `gearmesh` command line answers bad input and broken outputs with one line and exit
//! code 2 (a closed pipe: a quiet exit 0), never with a panic.

use std::os::unix::ffi::OsStrExt;
use std::process::{Command, Stdio};

fn gearmesh() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearmesh"))
}

/// Exit code and stderr of a run with `args`; stdout discarded.
fn run(args: &[&std::ffi::OsStr]) -> (i32, String) {
    let out = gearmesh()
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .stdout(Stdio::null())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

/// One line starting with "gearmesh: ", no panic, no backtrace.
fn assert_one_line(err: &str, expect: &str) {
    assert!(err.starts_with("gearmesh: "), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(expect), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
}

#[test]
fn help_exits_with_zero_and_prints_the_usage() {
    let out = gearmesh().arg("--help").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("usage: gearmesh static"));
    let out = gearmesh().args(["static", "-h"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
}

#[test]
fn bad_arguments_give_one_line_and_exit_code_2() {
    let bad = std::ffi::OsStr::from_bytes(b"--load=\xff\xfe");
    let cases: Vec<(Vec<&std::ffi::OsStr>, &str)> = vec![
        (vec![], "usage"),
        (vec![os("static"), bad], "is not valid UTF-8"),
        (
            vec![os("static"), os("--csv"), os("")],
            "--csv needs a directory name",
        ),
        (vec![os("static"), os("--load"), os("1e12")], "in (0, 1e5]"),
        (vec![os("static"), os("--load"), os("1e308")], "in (0, 1e5]"),
        (vec![os("static"), os("--load"), os("nan")], "in (0, 1e5]"),
        (vec![os("static"), os("--set"), os("m_n=nan")], "m_n"),
        (
            vec![os("static"), os("--set"), os("nothing=1")],
            "unknown parameter",
        ),
        (
            vec![
                os("static"),
                os("--set"),
                os("stiffness_model=constant"),
                os("--set"),
                os("c_prime=1e3"),
                os("--load"),
                os("50"),
            ],
            "no static equilibrium",
        ),
    ];
    for (args, expect) in cases {
        let (code, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_one_line(&err, expect);
    }
}

#[test]
fn a_full_disk_is_an_error_and_a_closed_pipe_a_quiet_exit() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = gearmesh()
        .args(["static", "--load", "50"])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_one_line(
        &String::from_utf8_lossy(&out.stderr),
        "No space left on device",
    );
    // A reader that closes the pipe at once.
    let mut child = gearmesh()
        .args(["static", "--load", "50,100"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_report_holds_no_null() {
    let out = gearmesh()
        .args(["static", "--load", "50,1e5"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    if out.status.code() == Some(0) {
        assert!(!text.contains("null"), "{text}");
    } else {
        assert_eq!(out.status.code(), Some(2));
        assert_one_line(&String::from_utf8_lossy(&out.stderr), "no finite");
    }
}
