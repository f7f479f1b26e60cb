//! Measures the authors' sources of knowledge against the plant (research-notes formulas).
//!
//! `cargo run --release -p naodrl-plant --example sources -- [episodes] [seed]`

use nao_plant::{DribblingParams, EndCause, EpisodeMetrics, Plant, PlantConfig, TaskConfig};
use std::collections::BTreeMap;

/// Kicking HQ source (research notes): near the ball align hard, far away turn to the ball.
fn kick_hq([rho, gamma, phi, _]: [f64; 4]) -> [f64; 3] {
    if rho < 100.0 {
        [120.0, -0.9 * phi, -phi]
    } else {
        [120.0, -0.1 * phi, gamma]
    }
}

/// Kicking LQ source (research notes): always the far branch of HQ.
fn kick_lq([_, gamma, phi, _]: [f64; 4]) -> [f64; 3] {
    [120.0, -0.1 * phi, gamma]
}

/// Dribbling source (research notes).
fn dribble([rho, gamma, phi, _]: [f64; 4]) -> [f64; 3] {
    [
        1.3 * rho - 0.5 * gamma.abs() - 0.5 * phi.abs(),
        -9.0 * phi,
        5.0 * (gamma - 0.4 * phi),
    ]
}

fn run(
    cfg: PlantConfig,
    seed: u64,
    episodes: u64,
    policy: fn([f64; 4]) -> [f64; 3],
) -> Vec<EpisodeMetrics> {
    let mut plant = Plant::new(cfg, seed).expect("valid config");
    let mut out = Vec::new();
    while (out.len() as u64) < episodes {
        let o = *plant.output();
        if o.done {
            out.push(*plant.last_metrics().expect("metrics after done"));
        }
        plant.step(&policy(o.obs));
    }
    out
}

fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|a| (a - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (v / n).sqrt())
}

fn causes(ms: &[EpisodeMetrics]) -> BTreeMap<&'static str, usize> {
    let mut c = BTreeMap::new();
    for m in ms {
        *c.entry(m.end.name()).or_insert(0) += 1;
    }
    c
}

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let episodes = args.first().copied().unwrap_or(2000);
    let seed = args.get(1).copied().unwrap_or(1);
    for (name, policy) in [("HQ", kick_hq as fn([f64; 4]) -> [f64; 3]), ("LQ", kick_lq)] {
        let ms = run(PlantConfig::default(), seed, episodes, policy);
        let goals: Vec<f64> = ms
            .iter()
            .map(|m| f64::from(u8::from(m.end == EndCause::Goal)))
            .collect();
        let (g, se) = mean_se(&goals);
        let (steps, _) = mean_se(&ms.iter().map(|m| m.steps as f64).collect::<Vec<_>>());
        println!(
            "kicking {name}: goal rate {:.1} % +- {:.1} (SE), mean steps {steps:.1}, ends {:?}",
            100.0 * g,
            100.0 * se,
            causes(&ms)
        );
    }
    let strict = DribblingParams {
        gamma_th: 15.0,
        phi_th: 15.0,
        ..DribblingParams::default()
    };
    for (name, p) in [
        ("paper thresholds 25 deg", DribblingParams::default()),
        ("code thresholds 15 deg", strict),
    ] {
        let ms = run(
            PlantConfig::with_task(TaskConfig::Dribbling(p)),
            seed,
            episodes,
            dribble,
        );
        report(name, &ms);
    }
}

fn report(name: &str, ms: &[EpisodeMetrics]) {
    let idx: Vec<_> = ms.iter().filter_map(|m| m.dribbling).collect();
    let (f, fse) = mean_se(&idx.iter().map(|d| d.fitness).collect::<Vec<_>>());
    let (s, sse) = mean_se(&idx.iter().map(|d| d.s_fmax_pct).collect::<Vec<_>>());
    let (t, tse) = mean_se(&idx.iter().map(|d| d.t_fs_pct).collect::<Vec<_>>());
    println!("dribbling ({name}): F {f:.1} % +- {fse:.1}, %S_Fmax {s:.1} +- {sse:.1}, %T_FS {t:.1} +- {tse:.1}, ends {:?}", causes(ms));
}
