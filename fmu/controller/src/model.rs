//! The [`fmi2::Model`] implementation: the variable table, parameters in, one controller step
//! per communication step.

use std::path::PathBuf;

use drl::{Controller, EpisodeEnd};
use fmi2::{Environment, Model, ModelInfo, StepError, Values, Variable};

use crate::fmu_state::ControllerState;
use crate::params::variables;
use crate::settings::{name, Settings};
use crate::telemetry::{StepInfo, Telemetry};
use crate::vr::*;

/// The `DrlController` FMU model.
pub struct ControllerModel {
    controller: Controller,
    policy_out: Option<PathBuf>,
    telemetry: Option<Telemetry>,
}

impl ControllerModel {
    /// The controller the parameters in `v` describe, and the policy file to write at the
    /// end; `with_policy` loads `policy_in` (a restored FMU state brings its own weights).
    fn build_controller(
        v: &Values,
        with_policy: bool,
    ) -> Result<(Controller, Option<PathBuf>), String> {
        let s = Settings::read(v)?;
        let mut controller =
            Controller::new(s.config, s.seed).map_err(|e| format!("configuration: {e}"))?;
        if let (true, Some(path)) = (with_policy, &s.policy_in) {
            controller
                .load_policy_file(path)
                .map_err(|e| format!("policy_in {}: {e}", path.display()))?;
        }
        controller.set_learning(s.learning);
        Ok((controller, s.policy_out))
    }

    /// The telemetry session, if the `telemetry` parameter asks for one: opened once per
    /// instance (at initialization, or at a restore into an instance that had no model).
    fn open_telemetry(v: &Values) -> Result<Option<Telemetry>, String> {
        let s = Settings::read(v)?;
        if !s.telemetry {
            return Ok(None);
        }
        let scheme = name(&s.config.scheme);
        Telemetry::open(&s.run_id, &scheme, s.telemetry_decimation, s.zenoh_config).map(Some)
    }

    fn write_outputs(&self, v: &mut Values, action: [f64; 3]) {
        v.set_real(VX, action[0]);
        v.set_real(VY, action[1]);
        v.set_real(VTHETA, action[2]);
        v.set_real(EPSILON, self.controller.epsilon());
        v.set_real(BETA, self.controller.beta());
        v.set_integer(
            EPISODE,
            self.controller.episode().min(i32::MAX as u64) as i32,
        );
        v.set_integer(
            UPDATES,
            self.controller.updates().min(i32::MAX as u64) as i32,
        );
        v.set_integer(
            REJECTED,
            self.controller.rejected_steps().min(i32::MAX as u64) as i32,
        );
    }
}

impl Model for ControllerModel {
    fn info() -> ModelInfo {
        ModelInfo::naodrl(
            "DrlController",
            "{5b0d3c52-8f1e-4c7a-9a41-6d2e0b7f3a11}",
            "Decentralized SARSA(lambda) walk controller for a NAO (DRL-Ind, \
                          DRL+CoSh, DRL+NeASh, CRL), after Leottau et al. 2019",
        )
    }

    fn variables() -> Vec<Variable> {
        variables()
    }

    fn new(values: &mut Values, _env: &Environment) -> Result<Self, String> {
        let (controller, policy_out) = ControllerModel::build_controller(values, true)?;
        let model = ControllerModel {
            controller,
            policy_out,
            telemetry: ControllerModel::open_telemetry(values)?,
        };
        model.write_outputs(values, [0.0; 3]);
        Ok(model)
    }

    fn do_step(&mut self, v: &mut Values, _time: f64, _step: f64) -> Result<(), StepError> {
        let obs = [v.real(RHO), v.real(GAMMA), v.real(PHI), v.real(PSI)];
        let n = self.controller.config().agents.len();
        let rewards = [v.real(REWARD_X), v.real(REWARD_Y), v.real(REWARD_THETA)];
        let done = v.boolean(DONE);
        let end = EpisodeEnd::from_flags(done, v.boolean(TRUNCATED));
        // Non-finite inputs cannot arrive through the glue (it refuses NaN at fmi2SetReal);
        // the controller still guards itself and counts a rejection in `rejected`.
        // Epsilon and beta of this step: a done step moves them on to the next episode's.
        let (epsilon, beta) = (self.controller.epsilon(), self.controller.beta());
        let episode = self.controller.episode();
        let a = if v.boolean(ROLLING) && !done {
            self.controller.step_without_update(&obs, &rewards[..n])
        } else {
            self.controller.step(&obs, &rewards[..n], end)
        };
        let mut action = [0.0; 3];
        action[..a.len()].copy_from_slice(a);
        if let Some(t) = self.telemetry.as_mut() {
            t.step(&StepInfo {
                episode,
                obs: &obs,
                action: &action[..n],
                rewards: &rewards[..n],
                done: end.is_end(),
                epsilon,
                beta,
                updates: self.controller.updates(),
                rejected: self.controller.rejected_steps(),
            });
        }
        self.write_outputs(v, action);
        Ok(())
    }

    fn terminate(&mut self, _values: &Values) -> Result<(), String> {
        match &self.policy_out {
            Some(path) => self
                .controller
                .save_policy_file(path)
                .map_err(|e| format!("policy_out {}: {e}", path.display())),
            None => Ok(()),
        }
    }

    // One decision per communication point, whatever its length: the step size only sets
    // when the next observation comes.
    const CAPABILITIES: fmi2::Capabilities = fmi2::Capabilities::FULL;

    fn save(&self) -> Result<Vec<u8>, String> {
        let tally = self
            .telemetry
            .as_ref()
            .map(Telemetry::tally)
            .unwrap_or_default();
        let snapshot = self.controller.snapshot();
        Ok(ControllerState { snapshot, tally }.encode())
    }

    fn load(values: &Values, _env: &Environment, bytes: &[u8]) -> Result<Self, String> {
        let ControllerState { snapshot, tally } = ControllerState::decode(bytes)?;
        let (mut controller, policy_out) = ControllerModel::build_controller(values, false)?;
        controller
            .restore(&snapshot)
            .map_err(|e| format!("FMU state: {e}"))?;
        let mut telemetry = ControllerModel::open_telemetry(values)?;
        if let Some(t) = telemetry.as_mut() {
            t.restore(tally);
        }
        Ok(ControllerModel {
            controller,
            policy_out,
            telemetry,
        })
    }

    /// Restores the controller and the episode's tally, and keeps the telemetry session:
    /// it is the instance's, not part of its state, and a second one must not be opened
    /// while the first lives.
    fn restore(&mut self, values: &Values, _env: &Environment, bytes: &[u8]) -> Result<(), String> {
        let ControllerState { snapshot, tally } = ControllerState::decode(bytes)?;
        let (mut controller, policy_out) = ControllerModel::build_controller(values, false)?;
        controller
            .restore(&snapshot)
            .map_err(|e| format!("FMU state: {e}"))?;
        self.controller = controller;
        self.policy_out = policy_out;
        if let Some(t) = self.telemetry.as_mut() {
            t.restore(tally);
        }
        Ok(())
    }
}
