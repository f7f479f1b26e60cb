//! The closed loop over zenoh: `naodrl robot` with a kicking policy trained here (2000 NeASh-SrcHQ
//! episodes, about a second in release) against
//! `naodrl robot-sim`, compared with the same policy evaluated in-process on the same plant.
//!
//! Modules of this test binary:
//! - `trained_policy_scores_the_same_over_zenoh_as_in_process`: the goal rate over the
//!   loop is within two standard errors of the in-process one.

use std::net::TcpListener;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use drl::presets::{kicking, Simulator, SourceQuality};
use drl::{Controller, EpisodeEnd, Scheme};
use nao_plant::{Plant, PlantConfig};

const BIN: &str = env!("CARGO_BIN_EXE_naodrl");

/// Kills the child when the test ends, however it ends.
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// Runs `episodes` episodes of `c` against `plant`; returns the goals.
fn play(c: &mut Controller, plant: &mut Plant, episodes: u64) -> u64 {
    let mut goals = 0;
    let mut done_episodes = 0;
    while done_episodes < episodes {
        let out = *plant.output();
        let a = c
            .step(
                &out.obs,
                &out.rewards,
                EpisodeEnd::from_flags(out.done, false),
            )
            .to_vec();
        if out.done {
            done_episodes += 1;
            goals += u64::from(plant.last_metrics().is_some_and(|m| m.outcome.goal()));
        }
        plant.step(&a);
    }
    goals
}

fn train(path: &Path) -> Controller {
    let mut c = Controller::new(
        kicking(Scheme::NeASh, SourceQuality::High, Simulator::TwoD),
        5,
    )
    .expect("preset");
    let mut plant = Plant::new(PlantConfig::default(), 11).expect("plant");
    play(&mut c, &mut plant, 2000);
    c.save_policy_file(path).expect("save policy");
    c.set_learning(false);
    c
}

#[test]
fn trained_policy_scores_the_same_over_zenoh_as_in_process() {
    let dir = tempfile::tempdir().expect("tempdir");
    let policy = dir.path().join("neash.policy");
    let mut frozen = train(&policy);
    let (seed, n) = (77u64, 120u64);
    let mut plant = Plant::new(PlantConfig::default(), seed).expect("plant");
    let goals_in = play(&mut frozen, &mut plant, n);
    let p_in = goals_in as f64 / n as f64;
    // A policy that never scores would make the comparison below say nothing.
    assert!(p_in > 0.15, "trained policy scores only {p_in}");

    let ep = format!("tcp/127.0.0.1:{}", free_port());
    let stats = dir.path().join("sim.json");
    let sim = Guard(
        Command::new(BIN)
            .args(["robot-sim", "--robot", "loop", "--endpoint", &ep, "--seed"])
            .arg(seed.to_string())
            .arg("--episodes")
            .arg(n.to_string())
            .args(["--duration", "120", "--stats"])
            .arg(&stats)
            .stderr(Stdio::null())
            .spawn()
            .expect("robot-sim"),
    );
    std::thread::sleep(Duration::from_millis(300));
    let mut bridge = Guard(
        Command::new(BIN)
            .args(["robot", "--robot", "loop", "--endpoint", &ep, "--policy"])
            .arg(&policy)
            .args(["--duration", "120"])
            .stderr(Stdio::null())
            .spawn()
            .expect("robot"),
    );
    let mut sim = sim;
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = sim.0.try_wait().expect("wait robot-sim") {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(130),
            "robot-sim did not finish"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success());
    let _ = bridge.0.kill();
    let st: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats")).expect("json");
    assert_eq!(st["episodes"], n);
    assert_eq!(st["expired_applied"], 0);
    let p_zenoh = st["goal_rate"].as_f64().expect("goal_rate");
    eprintln!("goal rate: in-process {p_in}, over zenoh {p_zenoh} ({n} episodes)");
    // Two independent proportions: the standard error of their difference.
    let p = (p_in + p_zenoh) / 2.0;
    let se = (2.0 * p * (1.0 - p) / n as f64).sqrt();
    assert!(
        (p_in - p_zenoh).abs() <= 2.0 * se,
        "in-process {p_in}, over zenoh {p_zenoh}, 2 se = {}",
        2.0 * se
    );
}
