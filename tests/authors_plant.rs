//! The `authors-2d` plant against the authors' own simulator (`reference/authors-2d/kicking`:
//! their code's trajectories of the HQ source from 50 fixed starts, noise off), through
//! `naodrl rollout`'s library: every row reproduced, positions to 1e-6 mm and angles to
//! 1e-9 deg, with the same contact step, the same end at the same step, and the same return.

use nao_plant::{wrap_deg, EndCause, KickModel};
use naodrl::rollout::{read_starts, roll, Actor, Episode, Frame, Options, SourceName};

use naodrl_integration::Scratch;

use crate::reference_data::{dir, table};

/// Their trajectory columns, in order.
const COLUMNS: [&str; 12] = [
    "rx", "ry", "rth", "bx", "by", "vx", "vy", "vth", "vb", "rho", "gamma", "phi",
];

/// Whether our value of `column` matches theirs: headings compared around the circle, angles
/// to 1e-9 deg, the return to 1e-9 relative, positions and speeds to 1e-6 mm (mm/s).
fn close(column: &str, ours: f64, theirs: f64) -> bool {
    let heading = matches!(column, "rth" | "robot_theta");
    let diff = if heading {
        wrap_deg(ours - theirs)
    } else {
        ours - theirs
    };
    let tol = match column {
        "return" => 1e-9 * theirs.abs().max(1.0),
        "rth" | "robot_theta" | "vth" | "gamma" | "phi" => 1e-9,
        _ => 1e-6,
    };
    diff.abs() <= tol
}

fn ours(e: &Episode, k: usize) -> [f64; 12] {
    let p = &e.periods[k];
    let [rx, ry, rth] = p.robot;
    let [bx, by] = p.ball;
    let [vx, vy, vth] = p.velocity;
    let [rho, gamma, phi] = p.obs;
    [
        rx,
        ry,
        rth,
        bx,
        by,
        vx,
        vy,
        vth,
        p.ball_speed,
        rho,
        gamma,
        phi,
    ]
}

/// Every row of `name`'s trajectories, its contact steps, ends and returns.
fn reproduces(name: &str, actor: Actor) {
    let starts = read_starts(&dir().join("kicking/starts.csv")).expect("their starts");
    let traj = table(&format!("kicking/{name}-trajectories.csv"));
    let eps = table(&format!("kicking/{name}-episodes.csv"));
    let opt = Options {
        model: KickModel::Authors2d,
        noise: Some(0.0),
        seed: 1,
        frame: Frame::Authors,
        max_steps: 1000,
    };
    let mut at = 0;
    for (i, start) in starts.iter().enumerate() {
        let id = start.id;
        let e = roll(start, &actor, &opt).expect("an episode");
        assert_eq!(
            e.periods.len() - 1,
            eps.get(i, "steps") as usize,
            "{id}: steps"
        );
        for k in 0..e.periods.len() {
            assert_eq!(
                (traj.get(at, "id") as u64, traj.get(at, "step") as usize),
                (id, k)
            );
            for (c, col) in COLUMNS.iter().enumerate() {
                let (mine, theirs) = (ours(&e, k)[c], traj.get(at, col));
                assert!(
                    close(col, mine, theirs),
                    "{id} step {k}: {col} ours {mine} theirs {theirs}"
                );
            }
            at += 1;
        }
        let contact = eps.get(i, "contact_step") as usize;
        assert_eq!(e.contact_step, Some(contact), "{id}: contact step");
        let push = eps.get(i, "push_speed");
        assert!((e.push_speed.expect("a push") - push).abs() <= 1e-6, "{id}");
        let end = match eps.text(i, "end") {
            "goal" => EndCause::Goal,
            "stopped" => EndCause::Stopped,
            other => panic!("{id}: an end {other} the data should not hold"),
        };
        assert_eq!(e.end, end, "{id}");
        if end == EndCause::Goal {
            let y = eps.get(i, "y_past_line");
            assert!(
                (e.y_past_line.expect("past the line") - y).abs() <= 1e-6,
                "{id}"
            );
            let y = eps.get(i, "y_cross");
            assert!((e.y_cross.expect("a crossing") - y).abs() <= 1e-6, "{id}");
        }
        let ret = eps.get(i, "return");
        assert!(
            (e.ret - ret).abs() <= 1e-9 * ret.abs().max(1.0),
            "{id}: return ours {} theirs {ret}",
            e.ret
        );
    }
    assert_eq!(at, traj.len(), "every row of {name}");
}

#[test]
fn hq_grid_reproduces_every_row_of_their_simulator() {
    let actor = Actor::Source {
        source: SourceName::KickingHq,
        continuous: false,
        first: None,
    };
    reproduces("hq-grid", actor);
}

#[test]
fn hq_continuous_reproduces_every_row_of_their_simulator() {
    // Their continuous source's first call is fed another vector: it commands (120, 0, 0).
    let actor = Actor::Source {
        source: SourceName::KickingHq,
        continuous: true,
        first: Some([120.0, 0.0, 0.0]),
    };
    reproduces("hq-continuous", actor);
}

/// `naodrl rollout` writes their columns, and every cell of both files equals theirs.
#[test]
fn the_rollout_command_writes_their_columns() {
    let s = Scratch::new();
    let out = s.path().join("out");
    s.run_ok(&[
        "rollout",
        "--starts",
        dir()
            .join("kicking/starts.csv")
            .to_str()
            .expect("a UTF-8 path"),
        "--frame",
        "authors",
        "--source",
        "kicking-hq",
        "--noise",
        "0",
        "--out",
        out.to_str().expect("a UTF-8 path"),
    ]);
    for name in ["trajectories.csv", "episodes.csv"] {
        let ours = std::fs::read_to_string(out.join(name)).expect("written");
        let theirs = std::fs::read_to_string(dir().join(format!("kicking/hq-grid-{name}")))
            .expect("their file");
        assert_eq!(ours.lines().next(), theirs.lines().next(), "{name}: header");
        assert_eq!(ours.lines().count(), theirs.lines().count(), "{name}: rows");
    }
    // Every cell of both files against theirs: the same columns, order and frame.
    for (name, exact) in [
        ("episodes.csv", &["id", "goal", "steps", "contact_step"][..]),
        ("trajectories.csv", &["id", "step"][..]),
    ] {
        let ours = crate::reference_data::read(&out.join(name));
        let theirs = table(&format!("kicking/hq-grid-{name}"));
        let header: Vec<String> = std::fs::read_to_string(out.join(name))
            .expect("written")
            .lines()
            .next()
            .expect("a header")
            .split(',')
            .map(str::to_owned)
            .collect();
        for i in 0..theirs.len() {
            for col in &header {
                if col == "end" {
                    assert_eq!(ours.text(i, col), theirs.text(i, col), "{name} row {i}");
                    continue;
                }
                let (a, b) = (ours.get(i, col), theirs.get(i, col));
                if exact.contains(&col.as_str()) || (a.is_nan() && b.is_nan()) {
                    assert!(
                        a == b || (a.is_nan() && b.is_nan()),
                        "{name} row {i}: {col}"
                    );
                    continue;
                }
                assert!(
                    close(col, a, b),
                    "{name} row {i}: {col} ours {a} theirs {b}"
                );
            }
        }
    }
}
