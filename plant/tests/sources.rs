//! The authors' sources of knowledge (drl's presets of the formulas of `docs/notes.md`),
//! measured on the plant over 1000 episodes each: the plant checked against the paper's
//! figures, and drl's sources checked against the plant.

use drl::source::LinearSource;
use nao_plant::{
    DribblingParams, EndCause, EpisodeMetrics, KickModel, Plant, PlantConfig, TaskConfig,
};

fn run(cfg: PlantConfig, seed: u64, episodes: usize, source: LinearSource) -> Vec<EpisodeMetrics> {
    let mut plant = Plant::new(cfg, seed).expect("valid config");
    let mut out = Vec::new();
    while out.len() < episodes {
        let o = *plant.output();
        if o.done {
            out.push(*plant.last_metrics().expect("metrics after done"));
        }
        plant.step(source.action(&o.obs).as_slice());
    }
    out
}

fn rate(ms: &[EpisodeMetrics], pred: impl Fn(&EpisodeMetrics) -> bool) -> f64 {
    ms.iter().filter(|m| pred(m)).count() as f64 / ms.len() as f64
}

#[test]
fn on_the_eq2_plant_both_sources_reach_the_ball_and_hq_scores_about_a_fifth() {
    let hq = run(PlantConfig::default(), 1, 1000, LinearSource::kicking_hq());
    let lq = run(PlantConfig::default(), 1, 1000, LinearSource::kicking_lq());
    let pushed = |m: &EpisodeMetrics| {
        matches!(
            m.outcome.end,
            EndCause::Goal | EndCause::Wide | EndCause::Stopped
        )
    };
    assert_eq!(rate(&hq, pushed), 1.0);
    assert_eq!(rate(&lq, pushed), 1.0);
    let (g_hq, g_lq) = (
        rate(&hq, |m| m.outcome.goal()),
        rate(&lq, |m| m.outcome.goal()),
    );
    // 2000-episode figures at seed 1: HQ 23.5 +- 0.9 %, LQ 20.3 +- 0.9 % (paper: HQ ~20 %).
    assert!((0.18..0.30).contains(&g_hq), "HQ {g_hq}");
    assert!((0.14..0.27).contains(&g_lq), "LQ {g_lq}");
    // LQ sends more balls wide (it hardly aligns near the ball).
    assert!(
        rate(&lq, |m| m.outcome.end == EndCause::Wide)
            > 3.0 * rate(&hq, |m| m.outcome.end == EndCause::Wide)
    );
}

#[test]
fn dribbling_source_fitness() {
    let cfg = PlantConfig::with_task(TaskConfig::Dribbling(DribblingParams::default()));
    let ms = run(cfg, 1, 1000, LinearSource::dribbling());
    let f: Vec<f64> = ms
        .iter()
        .map(|m| m.outcome.dribbling.expect("dribbling indices").fitness)
        .collect();
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    // 2000 episodes at seed 1: F 14.0 +- 0.2 % (paper, SimRobot 3D: about 45 %).
    assert!((10.0..20.0).contains(&mean), "F {mean}");
    assert!(rate(&ms, |m| m.outcome.end == EndCause::TargetReached) > 0.9);
}

#[test]
fn on_the_authors_plant_hq_scores_as_in_their_simulator_and_lq_only_reaches_the_ball() {
    let cfg = PlantConfig::kicking(KickModel::Authors2d);
    let hq = run(cfg, 1, 1000, LinearSource::kicking_hq());
    let lq = run(cfg, 1, 1000, LinearSource::kicking_lq());
    let stopped = |m: &EpisodeMetrics| m.outcome.end == EndCause::Stopped;
    // HQ's continuous velocity scores 12 of the authors' 50 noise-free starts in their own
    // simulator (reference data, `hq-continuous-episodes.csv`: 24 % +- 6 %): our drawn
    // starts fall within two of its standard errors; every other episode stops short. LQ
    // pushes every ball and scores none (the paper: "tuned only for achieving the ball").
    let g_hq = rate(&hq, |m| m.outcome.goal());
    eprintln!("HQ continuous on authors-2d: {g_hq}");
    assert!((0.12..0.36).contains(&g_hq), "HQ {g_hq}");
    assert_eq!(rate(&hq, |m| m.outcome.goal() || stopped(m)), 1.0);
    assert!(
        rate(&lq, |m| m.outcome.goal()) < 0.02,
        "LQ {}",
        rate(&lq, |m| m.outcome.goal())
    );
    assert_eq!(rate(&lq, |m| m.outcome.goal() || stopped(m)), 1.0);
}
