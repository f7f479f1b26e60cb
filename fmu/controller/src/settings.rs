//! What the controller's parameters set: [`Settings`], the drl configuration and the
//! instance's own settings, from the preset of Tables 1 and 2 that `task`, `scheme` and
//! `source` choose; and the public names of the choices.

use std::path::PathBuf;

use drl::presets::{self, FeatureKind, Simulator, SourceQuality};
use drl::sarsa::SarsaParams;
use drl::schedule::Decay;
use drl::source::LinearSource;
use drl::{ControllerConfig, Scheme};
pub use fmi2::items::{items, name, parse};
use fmi2::Values;
use nao_plant::Task;
use serde::Serialize;

use crate::vr::*;

/// The source of knowledge a scheme transfers from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Source {
    /// The kicking high-quality source (Table 1's SrcHQ rows).
    KickingHq,
    /// The kicking low-quality source (Table 1's SrcLQ rows).
    KickingLq,
    /// The dribbling source.
    Dribbling,
    /// Eq. 5 with the `k_*` gains and `offset_*` offsets (the low-quality kicking gains
    /// unless set).
    Linear,
    /// None (Ind, CRL, the mountain car).
    None,
}

impl Source {
    /// Every source, in the order of the `source` Enumeration.
    pub const ALL: [Source; 5] = [
        Source::KickingHq,
        Source::KickingLq,
        Source::Dribbling,
        Source::Linear,
        Source::None,
    ];

    /// The source for `task`, or an error naming what fits.
    pub(crate) fn for_task(self, task: Task) -> Result<Option<LinearSource>, String> {
        match (task, self) {
            (Task::Kicking, Source::KickingHq) => Ok(Some(LinearSource::kicking_hq())),
            (Task::Kicking, Source::KickingLq) => Ok(Some(LinearSource::kicking_lq())),
            (Task::Dribbling, Source::Dribbling) => Ok(Some(LinearSource::dribbling())),
            (_, Source::Linear) => Ok(Some(LinearSource::kicking_lq())),
            (_, Source::None) => Ok(None),
            (task, other) => Err(format!(
                "source \"{}\" does not fit task {} (kicking-hq, kicking-lq, dribbling, linear \
                 or none)",
                name(&other),
                name(&task)
            )),
        }
    }
}

/// Everything the parameters set: the drl configuration and the instance's own settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The preset's task.
    pub(crate) task: Task,
    /// The source of knowledge.
    pub(crate) source: Source,
    /// The learner.
    pub(crate) config: ControllerConfig,
    /// Seed of the controller's random generator.
    pub(crate) seed: u64,
    /// Learning on (else the greedy policy, frozen).
    pub(crate) learning: bool,
    /// Policy file to start from.
    pub(crate) policy_in: Option<PathBuf>,
    /// Policy file written at termination.
    pub(crate) policy_out: Option<PathBuf>,
    /// Publish telemetry on zenoh.
    pub(crate) telemetry: bool,
    /// Publish every Nth step's telemetry.
    pub(crate) telemetry_decimation: u32,
    /// Run id of the telemetry keys.
    pub(crate) run_id: String,
    /// A zenoh JSON5 configuration file for the telemetry.
    pub(crate) zenoh_config: Option<PathBuf>,
}

impl Settings {
    /// The preset of Tables 1 and 2 for `task`, `scheme` and `source`, and the default
    /// instance settings: what a master that sets nothing else runs.
    pub fn preset(task: Task, scheme: Scheme, source: Source) -> Result<Settings, String> {
        let quality = match source {
            Source::KickingLq => SourceQuality::Low,
            _ => SourceQuality::High,
        };
        let mut config = match task {
            Task::Kicking => presets::kicking(scheme, quality, Simulator::TwoD),
            Task::Dribbling => presets::dribbling(scheme, FeatureKind::Rbf),
            Task::MountainCar3d => presets::mountain_car(scheme),
        };
        config.source = source.for_task(task)?;
        Ok(Settings {
            task,
            source,
            config,
            seed: 1,
            learning: true,
            policy_in: None,
            policy_out: None,
            telemetry: false,
            telemetry_decimation: 10,
            run_id: "DrlController".into(),
            zenoh_config: None,
        })
    }

    /// The settings the parameters in `v` describe, in the order of the module doc.
    pub fn read(v: &Values) -> Result<Settings, String> {
        let task = parse(&Task::ALL, "task", v.item(TASK))?;
        let scheme = parse(&Scheme::ALL, "scheme", v.item(SCHEME))?;
        let source = parse(&Source::ALL, "source", v.item(SOURCE))?;
        let mut s = Settings::preset(task, scheme, source)?;
        let text = v.string(CONFIG);
        if !text.trim().is_empty() {
            s.config = toml::from_str(text)
                .map_err(|e| format!("parameter config is not a drl configuration: {e}"))?;
        }
        crate::params::apply(v, &mut s)?;
        Ok(s)
    }

    pub(crate) fn learners(&mut self) -> impl Iterator<Item = &mut SarsaParams> {
        let crl = self.config.crl.as_mut().map(|c| &mut c.sarsa);
        self.config
            .agents
            .iter_mut()
            .map(|a| &mut a.sarsa)
            .chain(crl)
    }

    pub(crate) fn learner(&self) -> Option<&SarsaParams> {
        match self.config.scheme {
            Scheme::Crl => self.config.crl.as_ref().map(|c| &c.sarsa),
            _ => self.config.agents.first().map(|a| &a.sarsa),
        }
    }

    /// The paper's initial Q for the scheme at discount `gamma`: 0 Ind, 3 NeASh, -3/gamma
    /// CoSh.
    pub(crate) fn paper_q0(&self, gamma: f64) -> f64 {
        match self.config.scheme {
            Scheme::NeASh => 3.0,
            Scheme::CoSh => -3.0 / gamma,
            _ => 0.0,
        }
    }

    pub(crate) fn gains(&mut self) -> Result<&mut drl::source::Gains, String> {
        self.config
            .source
            .as_mut()
            .map(|s| &mut s.default)
            .ok_or_else(|| "the configuration has no source".to_owned())
    }

    pub(crate) fn decay(&mut self, f: impl FnOnce(&mut f64, &mut u64)) -> Result<(), String> {
        match &mut self.config.exploration.decay {
            Decay::Exponential { dec, max_episodes } => {
                f(dec, max_episodes);
                Ok(())
            }
            other => Err(format!(
                "applies to the exponential decay; the configuration's is {other:?}"
            )),
        }
    }

    pub(crate) fn exponential(&self) -> Option<(f64, u64)> {
        match self.config.exploration.decay {
            Decay::Exponential { dec, max_episodes } => Some((dec, max_episodes)),
            _ => None,
        }
    }
}
