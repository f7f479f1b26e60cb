//! The `authors-2d` plant against the authors' own simulator (`reference/authors-2d/kicking`:
//! their code's trajectories of the HQ source from 50 fixed starts, noise off): every row
//! reproduced, positions to 1e-6 mm and angles to 1e-9 deg, with the same contact step, the
//! same end at the same step, and the same return.

use drl::presets::{kicking, Simulator, SourceQuality};
use drl::source::LinearSource;
use drl::{Controller, EpisodeEnd, FirstAction, Scheme};
use nalgebra::{Isometry2, Vector2};
use nao_plant::{wrap_deg, EndCause, KickModel, Plant, PlantConfig, TaskConfig, WorldView};

use crate::reference_data::{table, Table};

/// Their field frame from ours: the same field turned by 180 deg (their goal line x = 0,
/// the ball at (1500, 0); ours x = 4500 and (3000, 0)).
fn theirs_xy(x: f64, y: f64) -> [f64; 2] {
    [4500.0 - x, -y]
}

/// Our pose of their start `(x, y, theta deg)`.
fn our_pose(x: f64, y: f64, theta: f64) -> Isometry2<f64> {
    Isometry2::new(
        Vector2::new(4500.0 - x, -y),
        wrap_deg(theta + 180.0).to_radians(),
    )
}

/// The authors' plant with the noise off.
fn plant() -> Plant {
    let mut c = PlantConfig::kicking(KickModel::Authors2d);
    if let TaskConfig::Kicking(k) = &mut c.task {
        k.soccer.noise = 0.0;
    }
    Plant::new(c, 1).expect("a valid configuration")
}

/// The HQ source through the learners' action grid, opening with their fixed first action.
fn source() -> Controller {
    let mut c = kicking(Scheme::SourceOnly, SourceQuality::High, Simulator::TwoD);
    c.exploration.first_action = FirstAction::Fixed;
    Controller::new(c, 1).expect("a valid configuration")
}

/// One period of ours, in their frame and columns.
fn row(p: &Plant) -> [f64; 12] {
    let WorldView::Soccer {
        robot,
        robot_velocity,
        ball,
        ball_velocity,
        ..
    } = p.world()
    else {
        unreachable!("kicking")
    };
    let [rx, ry] = theirs_xy(robot.translation.x, robot.translation.y);
    let rth = wrap_deg(robot.rotation.angle().to_degrees() + 180.0);
    let [bx, by] = theirs_xy(ball.x, ball.y);
    let [vx, vy, vth] = robot_velocity;
    let [rho, gamma, phi, _] = p.output().obs;
    [
        rx,
        ry,
        rth,
        bx,
        by,
        vx,
        vy,
        vth,
        ball_velocity.norm(),
        rho,
        gamma,
        phi,
    ]
}

const COLUMNS: [&str; 12] = [
    "rx", "ry", "rth", "bx", "by", "vx", "vy", "vth", "vb", "rho", "gamma", "phi",
];

/// Whether `column` is an angle (deg) rather than a length or speed.
fn is_angle(column: &str) -> bool {
    matches!(column, "rth" | "vth" | "gamma" | "phi")
}

/// Our episode from start `id`: per-period rows, the contact step, the end, the return.
struct Episode {
    rows: Vec<[f64; 12]>,
    contact: Option<usize>,
    end: EndCause,
    ret: f64,
}

/// What commands the robot: the HQ source through the controller (snapped to the action
/// grid), or its continuous velocity.
#[derive(Clone, Copy)]
enum Actor {
    Grid,
    Continuous,
}

fn run(starts: &Table, id: usize, actor: Actor) -> Episode {
    let mut p = plant();
    let mut c = source();
    let hq = LinearSource::kicking_hq();
    p.restart_kicking_at(our_pose(
        starts.get(id, "x"),
        starts.get(id, "y"),
        starts.get(id, "theta"),
    ))
    .expect("a fresh kicking episode");
    let mut e = Episode {
        rows: vec![row(&p)],
        contact: None,
        end: EndCause::Running,
        ret: 0.0,
    };
    loop {
        let o = *p.output();
        let a = match actor {
            Actor::Grid if o.rolling => c.step_without_update(&o.obs, &o.rewards).to_vec(),
            Actor::Grid => c.step(&o.obs, &o.rewards, EpisodeEnd::None).to_vec(),
            // Their continuous source's first call is fed another vector: (120, 0, 0).
            Actor::Continuous if e.rows.len() == 1 => vec![120.0, 0.0, 0.0],
            Actor::Continuous => hq.action(&o.obs).as_slice().to_vec(),
        };
        let o = *p.step(&a);
        e.ret += o.rewards[0];
        e.rows.push(row(&p));
        if e.contact.is_none() && e.rows.last().expect("a row")[8] > 0.0 {
            e.contact = Some(e.rows.len() - 1);
        }
        if o.done {
            e.end = o.end;
            return e;
        }
        assert!(e.rows.len() < 1001, "start {id}: no end in 1000 periods");
    }
}

/// Every row of `file`'s trajectories, its contact steps, ends and returns.
fn reproduces(name: &str, actor: Actor) {
    let starts = table("kicking/starts.csv");
    let traj = table(&format!("kicking/{name}-trajectories.csv"));
    let eps = table(&format!("kicking/{name}-episodes.csv"));
    let mut at = 0;
    for id in 0..starts.len() {
        let ours = run(&starts, id, actor);
        let steps = eps.get(id, "steps") as usize;
        assert_eq!(ours.rows.len() - 1, steps, "start {id}: end step");
        for (k, mine) in ours.rows.iter().enumerate() {
            assert_eq!(traj.get(at, "id") as usize, id);
            assert_eq!(traj.get(at, "step") as usize, k);
            for (c, col) in COLUMNS.iter().enumerate() {
                let theirs = traj.get(at, col);
                let tol = if is_angle(col) { 1e-9 } else { 1e-6 };
                let diff = if *col == "rth" {
                    wrap_deg(mine[c] - theirs)
                } else {
                    mine[c] - theirs
                };
                assert!(
                    diff.abs() <= tol,
                    "start {id} step {k}: {col} ours {} theirs {theirs}",
                    mine[c]
                );
            }
            at += 1;
        }
        assert_eq!(
            ours.contact,
            Some(eps.get(id, "contact_step") as usize),
            "start {id}: contact step"
        );
        let end = match eps.text(id, "end") {
            "goal" => EndCause::Goal,
            "stopped" => EndCause::Stopped,
            other => panic!("start {id}: an end {other} the data should not hold"),
        };
        assert_eq!(ours.end, end, "start {id}");
        assert_eq!(ours.end == EndCause::Goal, eps.get(id, "goal") == 1.0);
        let ret = eps.get(id, "return");
        assert!(
            (ours.ret - ret).abs() <= 1e-9 * ret.abs().max(1.0),
            "start {id}: return ours {} theirs {ret}",
            ours.ret
        );
    }
    assert_eq!(at, traj.len(), "every row of {name}");
}

#[test]
fn hq_grid_reproduces_every_row_of_their_simulator() {
    reproduces("hq-grid", Actor::Grid);
}

#[test]
fn hq_continuous_reproduces_every_row_of_their_simulator() {
    reproduces("hq-continuous", Actor::Continuous);
}
