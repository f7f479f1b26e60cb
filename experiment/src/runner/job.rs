//! One job: a scheme's run, the controller against the plant until the episodes are done.

use std::path::Path;

use anyhow::Context as _;
use drl_controller::ControllerModel;
use fmi2::{Fmu, Model, NativeInstance, Slave};
use nao_plant::Task;
use plant_fmu::PlantModel;

use super::checkpoint::Checkpoint;
use super::Plan;
use crate::args::Via;
use crate::master::{initialize, EndedEpisode, Loop, StepSignals, VarMap};
use crate::report::EpisodeRecord;
use crate::scenario::Value;

/// Which job: a scheme (index into the scenario) and a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// Index of the scheme in the scenario.
    pub scheme: usize,
    /// Run index, from 0.
    pub run: usize,
}

/// A finished job.
#[derive(Debug, Clone)]
pub struct JobOutcome {
    /// One record per episode.
    pub records: Vec<EpisodeRecord>,
    /// Wall time of the job (s), 0 when reused.
    pub wall_s: f64,
    /// Whether it was read back from its run file (`--resume`) rather than run.
    pub reused: bool,
}

/// What every job shares.
pub struct Context<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// Where the packed FMUs are (FMU runs only).
    pub fmu_dir: Option<&'a Path>,
}

/// Zenoh telemetry of a run: one session shared by the jobs.
pub struct Telemetry {
    session: link::LinkSession,
    decimation: u32,
}

impl Telemetry {
    /// Opens the session (the loopback default, or a config file).
    pub fn open(config: Option<&Path>, decimation: u32) -> anyhow::Result<Telemetry> {
        let cfg = link::SessionConfig::of_process(None, config.map(Path::to_path_buf));
        let session = link::LinkSession::open(&cfg).context("opening the zenoh session")?;
        Ok(Telemetry {
            session,
            decimation: decimation.max(1),
        })
    }
}

/// A seed in FMI's Integer range, from the base seed, the run and a role.
fn seed(base: u64, run: usize, role: u64) -> i32 {
    // SplitMix64's finaliser, a hash rather than a generator: neighbouring inputs give
    // unrelated seeds. Every published run's seeds come from it, so it stays as it is.
    let mut z = base
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add((run as u64) << 8 | role);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) & 0x7FFF_FFFF) as i32
}

/// The controller's parameters for a job.
pub fn controller_params(plan: &Plan, job: &Job) -> Vec<(String, Value)> {
    let scheme = &plan.scenario.schemes[job.scheme];
    let mut p: Vec<(String, Value)> = vec![
        (
            "task".into(),
            Value::Text(fmi2::items::name(&plan.scenario.task)),
        ),
        ("scheme".into(), Value::Text(scheme.kind.clone())),
        (
            "seed".into(),
            Value::Int(seed(plan.seed, job.run, 2).into()),
        ),
        ("max_episodes".into(), Value::Int(plan.episodes as i64)),
    ];
    let source = scheme.source_for(plan.scenario.task);
    p.push(("source".into(), Value::Text(source)));
    let policy = plan
        .out
        .join("policies")
        .join(format!("{}-run-{}.policy", scheme.name, job.run));
    p.push((
        "policy_out".into(),
        Value::Text(policy.to_string_lossy().into_owned()),
    ));
    p.extend(
        scheme
            .params
            .iter()
            .map(|(k, v)| (k.clone(), v.get_ref().clone())),
    );
    p
}

/// The plant's parameters for a job.
pub fn plant_params(plan: &Plan, job: &Job) -> Vec<(String, Value)> {
    let mut p: Vec<(String, Value)> = vec![
        (
            "task".into(),
            Value::Text(fmi2::items::name(&plan.scenario.task)),
        ),
        (
            "seed".into(),
            Value::Int(seed(plan.seed, job.run, 1).into()),
        ),
    ];
    p.extend(
        plan.scenario
            .plant
            .iter()
            .map(|(k, v)| (k.clone(), v.get_ref().clone())),
    );
    p
}

/// The two packed FMUs, unpacked and loaded once per worker thread and instantiated per job
/// (an FMU unpacks tens of megabytes; its instances are independent).
pub struct LoadedFmus {
    controller: Fmu,
    plant: Fmu,
    cvars: VarMap,
    pvars: VarMap,
}

impl LoadedFmus {
    /// Loads `DrlController.fmu` and `NaoPlant.fmu` from `dir`.
    pub fn load(dir: &Path) -> anyhow::Result<LoadedFmus> {
        let controller = Fmu::load(&dir.join("DrlController.fmu"))?;
        let plant = Fmu::load(&dir.join("NaoPlant.fmu"))?;
        Ok(LoadedFmus {
            cvars: VarMap::from_description(controller.model_description()),
            pvars: VarMap::from_description(plant.model_description()),
            controller,
            plant,
        })
    }
}

/// Runs one job to its last episode, from its checkpoint when resuming. FMU runs load the
/// FMUs into `fmus` on first use.
pub fn run_job(
    ctx: &Context,
    job: &Job,
    fmus: &mut Option<LoadedFmus>,
    progress: &dyn Fn(u64),
) -> anyhow::Result<JobOutcome> {
    let name = format!("{}-{}", ctx.plan.scenario.schemes[job.scheme].name, job.run);
    match (ctx.plan.via, ctx.fmu_dir) {
        (Via::Fmu, Some(dir)) => {
            if fmus.is_none() {
                *fmus = Some(LoadedFmus::load(dir)?);
            }
            let f = fmus.as_ref().expect("loaded above");
            let c = f
                .controller
                .instantiate(&format!("controller-{name}"), false, false)?;
            let p = f
                .plant
                .instantiate(&format!("plant-{name}"), false, false)?;
            drive(ctx, job, c, p, &f.cvars, &f.pvars, progress)
        }
        _ => {
            let cvars = VarMap::from_variables(&ControllerModel::variables());
            let pvars = VarMap::from_variables(&PlantModel::variables());
            let c = NativeInstance::<ControllerModel>::new(&format!("controller-{name}"), None)?;
            let p = NativeInstance::<PlantModel>::new(&format!("plant-{name}"), None)?;
            drive(ctx, job, c, p, &cvars, &pvars, progress)
        }
    }
}

fn drive<C: Slave, P: Slave>(
    ctx: &Context,
    job: &Job,
    mut controller: C,
    mut plant: P,
    cvars: &VarMap,
    pvars: &VarMap,
    progress: &dyn Fn(u64),
) -> anyhow::Result<JobOutcome> {
    let plan = ctx.plan;
    let scheme = &plan.scenario.schemes[job.scheme];
    initialize(&mut controller, cvars, &controller_params(plan, job)).context("controller")?;
    initialize(&mut plant, pvars, &plant_params(plan, job)).context("plant")?;
    let mut lp = Loop::new(controller, plant, cvars, pvars, 0.2)?;
    let ckpt_path = plan
        .out
        .join("checkpoints")
        .join(format!("{}-run-{}.ckpt", scheme.name, job.run));
    let mut records = Vec::with_capacity(plan.episodes);
    if plan.resume && ckpt_path.exists() {
        let ck = Checkpoint::read(&ckpt_path)?;
        lp.controller.restore_state(&ck.controller)?;
        lp.plant.restore_state(&ck.plant)?;
        lp.steps = ck.steps;
        records = ck.records;
        progress(records.len() as u64);
    }
    let mut publisher = match &plan.telemetry {
        Some(t) => Some(link::telemetry::TelemetryPublisher::new(
            &t.session,
            &format!("{}.{}.r{}", plan.scenario.name, scheme.name, job.run),
            t.decimation,
        )?),
        None => None,
    };
    let mut sig = StepSignals::default();
    let mut last_ckpt = records.len();
    // A checkpoint is due every `checkpoint_every` episodes, but never takes more than 1/20
    // of the run: a CRL state is 70 MB, a DRL state under 1 MB.
    let mut last_ckpt_at = std::time::Instant::now();
    let mut ckpt_cost = std::time::Duration::ZERO;
    let mut episode_step: i64 = 0;
    while records.len() < plan.episodes {
        if plan.checkpoint_every > 0
            && records.len() >= last_ckpt + plan.checkpoint_every
            && last_ckpt_at.elapsed() >= ckpt_cost * 20
        {
            let started = std::time::Instant::now();
            Checkpoint {
                steps: lp.steps,
                records: records.clone(),
                controller: lp.controller.save_state()?,
                plant: lp.plant.save_state()?,
            }
            .write(&ckpt_path)?;
            last_ckpt = records.len();
            last_ckpt_at = std::time::Instant::now();
            ckpt_cost = started.elapsed();
        }
        let last = records.len() + 1 == plan.episodes;
        let end = lp.step(&mut sig, last)?;
        if let Some(p) = publisher.as_mut() {
            p.step_with(|| {
                let [epsilon, beta] = lp.schedule()?;
                anyhow::Ok(link::StepTelemetry {
                    utime: link::bridge::now_us(),
                    episode: records.len() as i64,
                    step: episode_step,
                    scheme: scheme.name.clone(),
                    state: sig.signals[..4].to_vec(),
                    action: sig.command.to_vec(),
                    reward: sig.signals[4..].to_vec(),
                    epsilon,
                    beta,
                })
            })?;
        }
        episode_step += 1;
        if let Some(end) = end {
            let record = record(plan, scheme, job, records.len(), &end);
            if let Some(p) = publisher.as_ref() {
                p.episode(&summary_message(plan, job, &record))?;
            }
            records.push(record);
            episode_step = 0;
            progress(1);
        }
    }
    lp.controller.terminate().context("controller terminate")?;
    lp.plant.terminate().context("plant terminate")?;
    let _ = std::fs::remove_file(&ckpt_path);
    Ok(JobOutcome {
        records,
        wall_s: 0.0,
        reused: false,
    })
}

/// The episode record of the runner's files.
fn record(
    plan: &Plan,
    scheme: &crate::scenario::SchemeSpec,
    job: &Job,
    episode: usize,
    end: &EndedEpisode,
) -> EpisodeRecord {
    let o = &end.outcome;
    let task = plan.scenario.task;
    EpisodeRecord {
        scheme: scheme.name.clone(),
        run: job.run as u32,
        episode: episode as u32,
        ret: o.mean_return,
        steps: o.steps as u32,
        end_cause: o.end.name().to_owned(),
        goal: (task == Task::Kicking).then_some(o.goal()),
        speed_pct: o.dribbling.map(|d| d.s_fmax_pct),
        fault_pct: o.dribbling.map(|d| d.t_fs_pct),
        fitness: o.dribbling.map(|d| d.fitness),
        metric: o.metric(task),
        epsilon: end.epsilon,
        beta: end.beta,
    }
}

fn summary_message(plan: &Plan, job: &Job, r: &EpisodeRecord) -> link::EpisodeSummary {
    link::EpisodeSummary {
        utime: link::bridge::now_us(),
        run: plan.scenario.name.clone(),
        scheme: r.scheme.clone(),
        run_index: job.run as i32,
        episode: i64::from(r.episode),
        steps: r.steps as i32,
        ret: r.ret,
        end_cause: r.end_cause.clone(),
        goal: r.goal.unwrap_or(false),
        speed_pct: r.speed_pct.unwrap_or(f64::NAN),
        fault_pct: r.fault_pct.unwrap_or(f64::NAN),
        fitness: r.fitness.unwrap_or(f64::NAN),
        epsilon: r.epsilon,
        beta: r.beta,
    }
}
