//! The co-simulation master: the controller stepped against the plant, one control period per
//! communication step, through [`fmi2::Slave`] (an imported FMU or the same model in-process).
//!
//! # Gauss-Seidel, controller first
//!
//! At communication point `t_k` the master reads the plant's outputs `y_k` (the observation,
//! the rewards, `done`, and `truncated` when the plant has one), gives them to the
//! controller, steps it, hands its command `u_k` to the plant and steps the plant to `t_k+1`.
//! The command for `[t_k, t_k+1]` depends on the observation at `t_k`, exactly as in the
//! authors' simulator. A Jacobi scheme (both slaves stepped on the previous exchange) would
//! hand the plant `u_k-1` and add one control period of latency that the paper's loop does not
//! have (the plant has its own, optional, latency switch for that).
//!
//! The state between two iterations is entirely inside the two slaves (their FMU states hold
//! their variables), so a checkpoint is the two serialized states and the step count.

use std::collections::HashMap;

use anyhow::{anyhow, bail, Context};
use fmi2::{Slave, VarType};

use crate::scenario::Value;
use nao_plant::{DribblingIndices, EndCause, EpisodeOutcome, Task};

/// Name -> (value reference, type) of one model's variables, and the items of its
/// Enumeration variables (so that `scheme = "NeASh"` sets the item's Integer value).
#[derive(Debug, Clone, Default)]
pub struct VarMap(
    HashMap<String, (u32, VarType)>,
    HashMap<String, Vec<(String, i32)>>,
);

impl VarMap {
    /// From a model's own table (the native path).
    pub fn from_variables(vars: &[fmi2::Variable]) -> VarMap {
        VarMap(
            vars.iter()
                .map(|v| (v.name.clone(), (v.vr, v.var_type)))
                .collect(),
            vars.iter()
                .filter_map(|v| {
                    let e = v.enumeration.as_ref()?;
                    let items = (e.items.iter().cloned()).zip(1..).collect();
                    Some((v.name.clone(), items))
                })
                .collect(),
        )
    }

    /// From a model description (the FMU path).
    pub fn from_description(md: &fmi2::ModelDescription) -> VarMap {
        VarMap(
            md.variables()
                .iter()
                .filter_map(|v| Some((v.name.clone(), (v.value_reference, v.var_type()?))))
                .collect(),
            md.variables()
                .iter()
                .filter_map(|v| {
                    let items = md.enumeration_items(v)?;
                    let items = items.iter().map(|i| (i.name.clone(), i.value)).collect();
                    Some((v.name.clone(), items))
                })
                .collect(),
        )
    }

    /// The Integer value of item `item` of the Enumeration variable `name`.
    pub fn item_value(&self, name: &str, item: &str) -> anyhow::Result<i32> {
        let Some(items) = self.1.get(name) else {
            bail!("variable {name} is not an Enumeration, so \"{item}\" cannot be set");
        };
        match items.iter().find(|(n, _)| n == item) {
            Some(&(_, value)) => Ok(value),
            None => {
                let names: Vec<&str> = items.iter().map(|(n, _)| n.as_str()).collect();
                bail!("{name} \"{item}\" is not one of {}", names.join(", "))
            }
        }
    }

    /// The value reference of `name`, which must have type `ty`.
    pub fn vr(&self, name: &str, ty: VarType) -> anyhow::Result<u32> {
        match self.0.get(name) {
            Some(&(vr, t)) if t == ty => Ok(vr),
            Some(&(_, t)) => bail!("variable {name} is a {}, not a {}", t.name(), ty.name()),
            None => bail!("the model has no variable {name}"),
        }
    }

    /// The value reference of `name`, whatever its type.
    pub fn get(&self, name: &str) -> Option<(u32, VarType)> {
        self.0.get(name).copied()
    }
}

/// Sets named parameters on a slave in initialization mode.
pub fn set_params(
    slave: &mut dyn Slave,
    vars: &VarMap,
    params: &[(String, Value)],
) -> anyhow::Result<()> {
    for (name, value) in params {
        let (vr, ty) = vars
            .get(name)
            .ok_or_else(|| anyhow!("the model has no parameter {name}"))?;
        let r = match (ty, value) {
            (VarType::Real, Value::Real(x)) => slave.set_real(&[vr], &[*x]),
            (VarType::Real, Value::Int(x)) => slave.set_real(&[vr], &[*x as f64]),
            (VarType::Integer, Value::Int(x)) => {
                let x = i32::try_from(*x).map_err(|_| anyhow!("{name} = {x} overflows an i32"))?;
                slave.set_integer(&[vr], &[x])
            }
            (VarType::Integer, Value::Text(item)) => {
                slave.set_integer(&[vr], &[vars.item_value(name, item)?])
            }
            (VarType::Boolean, Value::Bool(x)) => slave.set_boolean(&[vr], &[*x]),
            (VarType::String, Value::Text(x)) => slave.set_string(&[vr], &[x.as_str()]),
            _ => bail!("parameter {name} is a {}, not {value:?}", ty.name()),
        };
        r.with_context(|| format!("setting {name}"))?;
    }
    Ok(())
}

/// Brings a slave from instantiated to stepping, with its parameters.
pub fn initialize(
    slave: &mut dyn Slave,
    vars: &VarMap,
    params: &[(String, Value)],
) -> anyhow::Result<()> {
    slave.setup_experiment(0.0, None)?;
    slave.enter_initialization_mode()?;
    set_params(slave, vars, params)?;
    slave.exit_initialization_mode()?;
    Ok(())
}

/// Value references the loop moves every step.
#[derive(Debug, Clone)]
struct Wiring {
    plant_obs: [u32; 7],
    /// `done`, then `truncated` when the plant has one, then `rolling` when it has one.
    plant_ends: Vec<u32>,
    ctrl_obs: [u32; 7],
    /// `done`, then `truncated` when the plant has one (the same length as `plant_ends`).
    ctrl_ends: Vec<u32>,
    ctrl_cmd: [u32; 3],
    plant_cmd: [u32; 3],
    ctrl_diag: [u32; 2],
    plant_ep_reals: [u32; 4],
    plant_ep_ints: [u32; 2],
}

/// What the plant sends the controller every step: the observation and the three rewards.
pub const SIGNALS: [&str; 7] = [
    "rho",
    "gamma",
    "phi",
    "psi",
    "reward_x",
    "reward_y",
    "reward_theta",
];
/// What the controller sends the plant: the walk command.
pub const COMMANDS: [&str; 3] = ["vx", "vy", "vtheta"];

impl Wiring {
    fn new(c: &VarMap, p: &VarMap) -> anyhow::Result<Wiring> {
        let reals = |m: &VarMap, names: &[&str]| -> anyhow::Result<Vec<u32>> {
            names.iter().map(|n| m.vr(n, VarType::Real)).collect()
        };
        let arr7 = |v: Vec<u32>| -> [u32; 7] { v.try_into().expect("seven names") };
        let arr3 = |v: Vec<u32>| -> [u32; 3] { v.try_into().expect("three names") };
        let mut plant_ends = vec![p.vr("done", VarType::Boolean)?];
        let mut ctrl_ends = vec![c.vr("done", VarType::Boolean)?];
        // A plant without `truncated` (an older one) ends every episode in a terminal state:
        // the controller's `truncated` then keeps its start value, false.
        if p.get("truncated").is_some() {
            plant_ends.push(p.vr("truncated", VarType::Boolean)?);
            ctrl_ends.push(
                c.vr("truncated", VarType::Boolean)
                    .context("the plant reports truncations, the controller cannot take them")?,
            );
            // The roll of a kicked ball, period by period: the controller chooses and holds
            // its update (the authors' roll-out).
            if p.get("rolling").is_some() {
                plant_ends.push(p.vr("rolling", VarType::Boolean)?);
                ctrl_ends.push(
                    c.vr("rolling", VarType::Boolean).context(
                        "the plant reports its ball's roll, the controller cannot take it",
                    )?,
                );
            }
        }
        Ok(Wiring {
            plant_obs: arr7(reals(p, &SIGNALS)?),
            plant_ends,
            ctrl_obs: arr7(reals(c, &SIGNALS)?),
            ctrl_ends,
            ctrl_cmd: arr3(reals(c, &COMMANDS)?),
            plant_cmd: arr3(reals(p, &COMMANDS)?),
            ctrl_diag: [
                c.vr("epsilon", VarType::Real)?,
                c.vr("beta", VarType::Real)?,
            ],
            plant_ep_reals: reals(p, &["episode_return", "speed_pct", "fault_pct", "fitness"])?
                .try_into()
                .expect("four names"),
            plant_ep_ints: [
                p.vr("episode_steps", VarType::Integer)?,
                p.vr("end_cause", VarType::Integer)?,
            ],
        })
    }
}

/// An episode's end as the loop saw it: the plant's outcome, read back from its outputs, and
/// the controller's schedule during the episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndedEpisode {
    /// The plant's account of the episode.
    pub outcome: EpisodeOutcome,
    /// Exploration probability during the episode.
    pub epsilon: f64,
    /// Transfer probability during the episode.
    pub beta: f64,
}

/// One step's signals, for telemetry.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepSignals {
    /// rho, gamma, phi, psi, then the three rewards.
    pub signals: [f64; 7],
    /// The command the controller gave.
    pub command: [f64; 3],
    /// The plant's `done`.
    pub done: bool,
    /// The plant's `truncated` (false when it has none): the episode that `done` ends was
    /// cut short rather than ended in a terminal state.
    pub truncated: bool,
}

/// The closed loop of a controller and a plant.
pub struct Loop<C, P> {
    /// The controller slave.
    pub controller: C,
    /// The plant slave.
    pub plant: P,
    wiring: Wiring,
    /// The plant runs the dribbling task: its dribbling indices are part of an outcome.
    dribbling: bool,
    step_size: f64,
    /// Communication steps taken so far.
    pub steps: u64,
}

impl<C: Slave, P: Slave> Loop<C, P> {
    /// A loop over two initialized slaves whose variables `cvars` and `pvars` describe.
    pub fn new(
        controller: C,
        mut plant: P,
        cvars: &VarMap,
        pvars: &VarMap,
        step_size: f64,
    ) -> anyhow::Result<Self> {
        let mut task = [0];
        plant.get_integer(&[pvars.vr("task", VarType::Integer)?], &mut task)?;
        let dribbling =
            task[0] == pvars.item_value("task", &fmi2::items::name(&Task::Dribbling))?;
        Ok(Loop {
            controller,
            plant,
            wiring: Wiring::new(cvars, pvars)?,
            dribbling,
            step_size,
            steps: 0,
        })
    }

    /// The controller's epsilon and beta now.
    pub fn schedule(&mut self) -> anyhow::Result<[f64; 2]> {
        let mut diag = [0.0; 2];
        self.controller
            .get_real(&self.wiring.ctrl_diag, &mut diag)?;
        Ok(diag)
    }

    /// One communication step; returns the episode that ended at its start, if one did.
    /// With `last`, the controller consumes an episode end and the plant is not stepped (the
    /// run is over once the controller has made its terminal update).
    pub fn step(
        &mut self,
        sig: &mut StepSignals,
        last: bool,
    ) -> anyhow::Result<Option<EndedEpisode>> {
        let w = &self.wiring;
        let t = self.steps as f64 * self.step_size;
        self.plant.get_real(&w.plant_obs, &mut sig.signals)?;
        let mut ends = [false; 3];
        let ends = &mut ends[..w.plant_ends.len()];
        self.plant.get_boolean(&w.plant_ends, ends)?;
        sig.done = ends[0];
        sig.truncated = ends.get(1).is_some_and(|&t| t && sig.done);
        let end = if sig.done {
            let mut reals = [0.0; 4];
            let mut ints = [0; 2];
            let mut diag = [0.0; 2];
            self.plant.get_real(&w.plant_ep_reals, &mut reals)?;
            self.plant.get_integer(&w.plant_ep_ints, &mut ints)?;
            self.controller.get_real(&w.ctrl_diag, &mut diag)?;
            let end = EndCause::from_code(ints[1])
                .with_context(|| format!("the plant's end_cause {} is no end cause", ints[1]))?;
            let dribbling = self.dribbling.then_some(DribblingIndices {
                s_fmax_pct: reals[1],
                t_fs_pct: reals[2],
                fitness: reals[3],
            });
            let outcome = EpisodeOutcome::new(ints[0].max(0) as u64, reals[0], end, dribbling);
            Some(EndedEpisode {
                outcome,
                epsilon: diag[0],
                beta: diag[1],
            })
        } else {
            None
        };
        self.controller.set_real(&w.ctrl_obs, &sig.signals)?;
        self.controller.set_boolean(&w.ctrl_ends, ends)?;
        self.controller
            .do_step(t, self.step_size)
            .context("controller doStep")?;
        self.controller.get_real(&w.ctrl_cmd, &mut sig.command)?;
        if !(last && sig.done) {
            self.plant.set_real(&w.plant_cmd, &sig.command)?;
            self.plant
                .do_step(t, self.step_size)
                .context("plant doStep")?;
            self.steps += 1;
        }
        Ok(end)
    }
}
