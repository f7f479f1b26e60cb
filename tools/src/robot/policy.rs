//! The bridge's policy: a `drl::Controller` fed with the robot's state, frozen or learning
//! online with the reward the robot reports, and its step telemetry.
//!
//! The controller follows the contract's step protocol; the robot state carries
//! `episode`, `done` and `reward[3]` for it. A lost terminal state would make the next
//! update bridge two episodes, so when the episode number moves without a `done` the
//! controller gets a terminal step first (reward 0) and the gap is counted.

use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};

use anyhow::Context;
use drl::presets::{kicking, Simulator, SourceQuality};
use drl::{Controller, ControllerConfig, EpisodeEnd, Scheme};
use link::bridge::{now_us, CommandPolicy, WalkLimits};
use link::telemetry::TelemetryPublisher;
use link::{RobotState, StepTelemetry};

use super::judge::{Judged, KickJudge};

/// Counters of the policy side of a bridge.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct PolicyCounters {
    /// States given to the controller.
    pub steps: u64,
    /// Terminal states seen.
    pub terminals: u64,
    /// Episode changes without a terminal state (the terminal was lost).
    pub missed_terminals: u64,
    /// Telemetry publications that failed.
    pub telemetry_errors: u64,
    /// Interruptions (ball out of sight, link down, robot restarted): the pending step was
    /// dropped, so no update bridges them.
    pub interruptions: u64,
    /// States answered with zero without stepping the controller, because the task's judge
    /// (`--task-reward`) holds: the kicked ball rolls, or the episode is over.
    pub held: u64,
}

/// The controller and its bookkeeping, shared between the bridge (which calls it) and the
/// command (which saves the policy and reports at exit).
pub struct Online {
    controller: Controller,
    scheme: String,
    telemetry: Option<TelemetryPublisher>,
    /// Episode and `done` of the last state given to the controller.
    last: Option<(i64, bool)>,
    counters: PolicyCounters,
    /// The task's reward and ends computed here from the state (`--task-reward`), for a
    /// robot that reports none.
    judge: Option<KickJudge>,
}

impl Online {
    /// Wraps `controller`; step telemetry goes to `telemetry` if given.
    pub fn new(controller: Controller, telemetry: Option<TelemetryPublisher>) -> Self {
        let scheme = scheme_name(controller.config().scheme).to_owned();
        Self {
            controller,
            scheme,
            telemetry,
            last: None,
            counters: PolicyCounters::default(),
            judge: None,
        }
    }

    /// Judges the task's reward and ends with `judge` instead of taking the state's.
    pub fn set_judge(&mut self, judge: KickJudge) {
        self.judge = Some(judge);
    }

    /// The judge, if any.
    pub fn judge(&self) -> Option<&KickJudge> {
        self.judge.as_ref()
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The counters.
    pub fn counters(&self) -> PolicyCounters {
        self.counters
    }

    /// The controller's command for a validated state.
    pub fn command(&mut self, s: &RobotState) -> [f64; 3] {
        let judged;
        // A robot's own `done` is terminal; the judge says when a task end bootstraps.
        let mut truncated = false;
        let s = match self.judge.as_mut().map(|j| j.judge(s)) {
            None => s,
            Some(Judged::Hold) => {
                self.counters.held += 1;
                return [0.0; 3];
            }
            Some(Judged::Step {
                reward,
                done,
                truncated: t,
            }) => {
                truncated = t;
                judged = RobotState {
                    reward: [reward; 3],
                    done,
                    ..s.clone()
                };
                &judged
            }
        };
        let n = self.controller.config().agents.len().min(3);
        let obs = s.observation();
        if let Some((episode, done)) = self.last {
            if s.episode > episode && !done {
                self.counters.missed_terminals += 1;
                self.controller
                    .step(&obs, &[0.0; 3][..n], EpisodeEnd::Terminal);
            }
        }
        self.last = Some((s.episode, s.done));
        self.counters.steps += 1;
        self.counters.terminals += u64::from(s.done);
        let rewards = &s.reward[..n];
        let episode = self.controller.episode();
        let end = EpisodeEnd::from_flags(s.done, truncated);
        let action = self.controller.step(&obs, rewards, end).to_vec();
        let mut out = [0.0; 3];
        out[..action.len().min(3)].copy_from_slice(&action[..action.len().min(3)]);
        if let Some(t) = self.telemetry.as_mut() {
            let msg = StepTelemetry {
                utime: now_us(),
                episode: i64::try_from(episode).unwrap_or(i64::MAX),
                step: i64::try_from(self.counters.steps).unwrap_or(i64::MAX),
                scheme: self.scheme.clone(),
                state: obs.to_vec(),
                action,
                reward: rewards.to_vec(),
                epsilon: self.controller.epsilon(),
                beta: self.controller.beta(),
            };
            if t.step(&msg).is_err() {
                self.counters.telemetry_errors += 1;
            }
        }
        out
    }
}

impl Online {
    /// The loop was interrupted: no update may connect the last step with the next one, and
    /// the episode bookkeeping starts again (a restarted robot counts its episodes anew).
    pub fn interrupt(&mut self) {
        if self.last.is_some() {
            self.counters.interruptions += 1;
        }
        self.controller.interrupt();
        if let Some(j) = self.judge.as_mut() {
            j.interrupt();
        }
        self.last = None;
    }
}

/// A handle on the shared [`Online`], given to the bridge as its policy.
#[derive(Clone)]
pub struct SharedPolicy(pub Arc<Mutex<Online>>);

impl SharedPolicy {
    /// Locks the controller (a panic in another holder leaves plain data, so go on).
    pub fn lock(&self) -> MutexGuard<'_, Online> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl CommandPolicy for SharedPolicy {
    fn command(&mut self, state: &RobotState) -> [f64; 3] {
        self.lock().command(state)
    }

    fn interrupt(&mut self) {
        self.lock().interrupt();
    }
}

/// The scheme's name as the runner's reports write it.
pub fn scheme_name(s: Scheme) -> &'static str {
    match s {
        Scheme::Ind => "DRL-Ind",
        Scheme::CoSh => "DRL-CoSh",
        Scheme::NeASh => "DRL-NeASh",
        Scheme::Crl => "CRL",
        Scheme::SourceOnly => "SrcHQ",
    }
}

/// The bridge's controller: the policy file if given (frozen unless `learn`); without one,
/// the kicking high-quality source alone (SourceOnly), or, with `learn`, a fresh
/// NeASh learner transferring from that source.
pub fn load_controller(
    policy: Option<&Path>,
    learn: bool,
    seed: u64,
) -> anyhow::Result<Controller> {
    let mut c = match policy {
        Some(path) => {
            let bytes = std::fs::read(path)
                .with_context(|| format!("reading policy {}", path.display()))?;
            Controller::from_policy(&bytes, seed)
                .with_context(|| format!("loading policy {}", path.display()))?
        }
        None => {
            let scheme = if learn {
                Scheme::NeASh
            } else {
                Scheme::SourceOnly
            };
            Controller::new(kicking(scheme, SourceQuality::High, Simulator::TwoD), seed)
                .context("building the kicking controller")?
        }
    };
    let cfg = c.config();
    if cfg.obs_len != 4 || cfg.agents.len() != 3 {
        anyhow::bail!(
            "the bridge drives a walk: it needs a soccer policy (4 observations, 3 agents), \
             this one has {} observations and {} agents",
            cfg.obs_len,
            cfg.agents.len()
        );
    }
    c.set_learning(learn);
    Ok(c)
}

/// The walk's limits: the range of each agent's action set.
pub fn limits_of(cfg: &ControllerConfig) -> WalkLimits {
    let range = |i: usize| {
        cfg.agents
            .get(i)
            .map_or([0.0; 2], |a| [a.actions.min, a.actions.max])
    };
    let [vx, vy, vtheta] = [0, 1, 2].map(range);
    WalkLimits { vx, vy, vtheta }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A learning controller two steps into episode 0.
    fn two_steps_learning() -> Online {
        let c = load_controller(None, true, 3).unwrap();
        let mut online = Online::new(c, None);
        online.command(&state(0, false, 0.0));
        online.command(&state(0, false, -1.0));
        online
    }

    fn state(episode: i64, done: bool, reward: f64) -> RobotState {
        RobotState {
            robot_id: "nao".into(),
            rho: 500.0,
            gamma: 12.0,
            phi: -30.0,
            psi: 1500.0,
            episode,
            done,
            reward: [reward; 3],
            ..RobotState::default()
        }
    }

    #[test]
    fn source_only_answers_the_snapped_hq_source() {
        let c = load_controller(None, false, 1).unwrap();
        let r = nao_plant::WalkRange::KICKING;
        assert_eq!(limits_of(c.config()), WalkLimits::new(r.min, r.max));
        let mut online = Online::new(c, None);
        // Far branch: vx 120, vy = -0.1 * -30 = 3 -> nearest of the 10 mm/s grid is 0,
        // vth = gamma = 12 -> nearest of the 3.75 deg/s grid is 11.25.
        assert_eq!(online.command(&state(0, false, 0.0)), [120.0, 0.0, 11.25]);
    }

    #[test]
    fn a_lost_terminal_is_counted_and_closes_the_episode() {
        let mut online = two_steps_learning();
        assert_eq!(online.controller().episode(), 0);
        // Episode 1 begins without a done state: one terminal step is inserted.
        online.command(&state(1, false, 0.0));
        assert_eq!(online.controller().episode(), 1);
        assert_eq!(online.counters().missed_terminals, 1);
        // A received terminal closes episode 1 without counting a gap.
        assert_eq!(online.command(&state(1, true, 50.0)), [0.0; 3]);
        online.command(&state(2, false, 0.0));
        assert_eq!(online.controller().episode(), 2);
        let c = online.counters();
        assert_eq!((c.missed_terminals, c.terminals, c.steps), (1, 1, 5));
    }

    #[test]
    fn an_interruption_makes_no_update_across_it() {
        let mut online = two_steps_learning();
        let updates = online.controller().updates();
        assert_eq!(updates, 1);
        // The ball went out of sight: the next step starts a new pending pair, no update.
        online.interrupt();
        online.command(&state(0, false, -1.0));
        assert_eq!(online.controller().updates(), updates);
        online.command(&state(0, false, -1.0));
        assert_eq!(online.controller().updates(), updates + 1);
        // A restarted robot counts its episodes from 0 again: no missed terminal for that.
        online.interrupt();
        online.command(&state(0, false, 0.0));
        let c = online.counters();
        assert_eq!((c.interruptions, c.missed_terminals, c.steps), (2, 0, 5));
    }
}
