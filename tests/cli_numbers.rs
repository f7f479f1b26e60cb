//! Numbers on the command line and in messages: every numeric option takes a negative value,
//! so that a wrong number gets the command's own message rather than clap's "unexpected
//! argument '-0'"; and the numbers a message quotes print in their shortest round-trip form
//! (`5e-324`, `1e300`), never as hundreds of digits. Run through the real binary.

use clap::error::ErrorKind;
use naodrl_integration::{controller_fmu, Scratch};

/// Runs `naodrl ARGS` in a scratch directory, expecting a failure; its stderr.
fn refused(args: &[&str]) -> String {
    let err = Scratch::new().run_err(args);
    assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
    err
}

#[test]
fn a_negative_number_reaches_the_commands_own_check() {
    let fmu = controller_fmu().to_str().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (
            &[
                "simulate",
                fmu,
                "--stop-time",
                "1",
                "--step-size",
                "-0.1",
                "--out",
                "x.csv",
            ],
            "need a positive step size",
        ),
        (
            &[
                "robot-sim",
                "--robot",
                "x",
                "--clock-skew",
                "-10",
                "--loss",
                "-0.5",
            ],
            "--loss must be a probability in 0..=1, got -0.5",
        ),
        (
            &[
                "robot",
                "--robot",
                "x",
                "--search-turn",
                "-20",
                "--timeout",
                "-1",
            ],
            "--timeout must be a positive number of seconds, got -1",
        ),
        (
            &["record", "--out", "x.lcmlog", "--duration", "-1e300"],
            "--duration must be a non-negative number of seconds, got -1e300",
        ),
        (
            &[
                "rollout",
                "--starts",
                "s.csv",
                "--source",
                "kicking-hq",
                "--noise",
                "-0.5",
                "--out",
                "o",
            ],
            "--noise -0.5: a NOISE level is finite and not negative",
        ),
        (
            &["run", "kicking-2d.toml", "--runs", "-2", "--out", "o"],
            "invalid value '-2' for '--runs <RUNS>'",
        ),
    ];
    for (args, want) in cases {
        let err = refused(args);
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

#[test]
fn a_negative_start_time_is_taken() {
    let scratch = Scratch::new();
    let fmu = controller_fmu().to_str().unwrap();
    scratch.run_ok(&[
        "simulate",
        fmu,
        "--start-time",
        "-0.5",
        "--stop-time",
        "0.25",
        "--step-size",
        "0.25",
        "--set",
        "q0=-3",
        "--out",
        "out.csv",
    ]);
    let csv = std::fs::read_to_string(scratch.join("out.csv")).unwrap();
    let times: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(times, ["-0.5", "-0.25", "0", "0.25"], "{csv}");
}

/// Every option of every subcommand, given `-1`: a numeric one takes it as its value (and may
/// refuse it, or miss a required argument); only a free-text option (a path, a name) or a
/// choice of named items may read it as the next flag. So no numeric option, of any type, is
/// left out.
#[test]
fn only_free_text_options_read_a_hyphen_as_a_flag() {
    let cmd = naodrl::cli::command();
    let mut numeric = 0;
    for sub in cmd.get_subcommands() {
        for arg in sub.get_arguments().filter(|a| !a.is_positional()) {
            let Some(long) = arg.get_long() else { continue };
            if !arg.get_action().takes_values() {
                continue;
            }
            let flag = format!("--{long}");
            let result = naodrl::cli::try_parse_from(["naodrl", sub.get_name(), &flag, "-1"]);
            let unknown = matches!(&result, Err(e) if e.kind() == ErrorKind::UnknownArgument);
            let ty = arg.get_value_parser().type_id();
            let free_text = ty == std::any::TypeId::of::<String>()
                || ty == std::any::TypeId::of::<std::path::PathBuf>()
                || !arg.get_possible_values().is_empty();
            assert!(
                !unknown || free_text,
                "naodrl {} {flag} -1: {}",
                sub.get_name(),
                result.err().unwrap()
            );
            numeric += usize::from(naodrl::cli::takes_number(arg));
        }
    }
    assert!(numeric >= 30, "only {numeric} numeric options found");
}

#[test]
fn a_bound_prints_in_its_shortest_form() {
    let fmu = controller_fmu().to_str().unwrap();
    for (value, want) in [
        (
            "0",
            "value 0 for variable \"alpha\" (vr 12) is outside [5e-324, 1]",
        ),
        (
            "1e300",
            "value 1e300 for variable \"alpha\" (vr 12) is outside [5e-324, 1]",
        ),
    ] {
        let set = format!("alpha={value}");
        let err = refused(&[
            "simulate",
            fmu,
            "--stop-time",
            "0.2",
            "--step-size",
            "0.2",
            "--set",
            &set,
            "--out",
            "x.csv",
        ]);
        assert!(err.contains(want), "{err}");
        assert!(err.lines().all(|l| l.len() < 200), "{err}");
    }
}
