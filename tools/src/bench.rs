//! `naodrl bench`: medians of per-step costs measured in one run, so their ratios compare like
//! with like: the DRL and CRL kicking learners (Table 4), one plant step, a controller doStep
//! through the packed FMU against the same step natively, and the bridge's round trip over
//! zenoh on loopback.

use std::hint::black_box;
use std::time::Instant;

use anyhow::Context;
use drl::bench::Workload;
use drl::Scheme;
use drl_controller::{vr, ControllerModel};
use fmi2::{Fmu, NativeInstance, Slave};
use nao_plant::{Plant, PlantConfig};
use serde::Serialize;

/// Everything `naodrl bench --json` prints.
#[derive(Debug, Serialize)]
pub struct BenchReport {
    /// Median DRL kicking step (3 learners, Ind), us.
    pub drl_step_us: f64,
    /// Median DRL+NeASh kicking step, us.
    pub drl_neash_step_us: f64,
    /// Median DRL+CoSh kicking step, us.
    pub drl_cosh_step_us: f64,
    /// Median CRL kicking step (4080 joint actions), us.
    pub crl_step_us: f64,
    /// crl_step_us / drl_step_us.
    pub crl_over_drl: f64,
    /// DRL weights and traces, MB (1e6 bytes).
    pub drl_memory_mb: f64,
    /// CRL weights and traces, MB.
    pub crl_memory_mb: f64,
    /// CRL weight table alone, MB (the paper's 70 MB).
    pub crl_weights_mb: f64,
    /// Median kicking plant step, us.
    pub plant_step_us: f64,
    /// Median controller doStep through the imported FMU, us.
    pub fmu_step_us: Option<f64>,
    /// Median controller doStep through the native instance, us.
    pub native_step_us: f64,
    /// fmu_step_us / native_step_us.
    pub fmu_over_native: Option<f64>,
    /// Median state -> command round trip through the bridge, us.
    pub bridge_rtt_p50_us: Option<f64>,
    /// 99th percentile of the same, us.
    pub bridge_rtt_p99_us: Option<f64>,
    /// Median time a restarted robot (new session, seq again at 1, a state every 20 ms)
    /// needs from its first state to a walking command, over 20 restarts, ms.
    pub restart_to_walk_p50_ms: Option<f64>,
    /// The longest of those restarts, ms.
    pub restart_to_walk_max_ms: Option<f64>,
}

/// Median of per-step times (us) over batches of `batch` calls, after `warmup` calls.
fn median_us(steps: usize, mut f: impl FnMut()) -> f64 {
    let batch = 50;
    for _ in 0..(steps / 5).max(batch) {
        f();
    }
    let mut per_step: Vec<f64> = (0..(steps / batch).max(5))
        .map(|_| {
            let t = Instant::now();
            for _ in 0..batch {
                f();
            }
            t.elapsed().as_secs_f64() * 1e6 / batch as f64
        })
        .collect();
    per_step.sort_by(f64::total_cmp);
    per_step[per_step.len() / 2]
}

fn learner(scheme: Scheme, steps: usize) -> anyhow::Result<(f64, f64, f64)> {
    let mut w = Workload::kicking(scheme, 7).context("kicking workload")?;
    let us = median_us(steps, || {
        black_box(w.step());
    });
    let (weights, traces) = w.controller().memory_bytes();
    Ok((us, (weights + traces) as f64 / 1e6, weights as f64 / 1e6))
}

fn plant_step(steps: usize) -> anyhow::Result<f64> {
    let mut plant = Plant::new(PlantConfig::default(), 3)?;
    Ok(median_us(steps, || {
        let [_, gamma, phi, _] = plant.output().obs;
        black_box(plant.step(&[120.0, -0.1 * phi, gamma]));
    }))
}

/// A controller slave fed a fixed cycle of observations.
fn controller_steps(slave: &mut dyn Slave, steps: usize) -> anyhow::Result<f64> {
    slave.setup_experiment(0.0, None)?;
    slave.enter_initialization_mode()?;
    let neash = drl::Scheme::ALL
        .iter()
        .position(|s| *s == drl::Scheme::NeASh);
    slave.set_integer(&[vr::SCHEME.0], &[neash.map_or(1, |k| k as i32 + 1)])?;
    slave.exit_initialization_mode()?;
    let ins = [
        vr::RHO.0,
        vr::GAMMA.0,
        vr::PHI.0,
        vr::PSI.0,
        vr::REWARD_X.0,
        vr::REWARD_Y.0,
        vr::REWARD_THETA.0,
    ];
    let outs = [vr::VX.0, vr::VY.0, vr::VTHETA.0];
    let mut k = 0u64;
    let mut cmd = [0.0; 3];
    let mut failed = None;
    let us = median_us(steps, || {
        let x = (k % 40) as f64;
        let signals = [
            1000.0 - 20.0 * x,
            30.0 - x,
            60.0 - 2.0 * x,
            1500.0,
            -0.8,
            -0.8,
            -0.8,
        ];
        let done = k % 40 == 39;
        let r = slave
            .set_real(&ins, &signals)
            .and_then(|_| slave.set_boolean(&[vr::DONE.0], &[done]))
            .and_then(|_| slave.do_step(k as f64 * 0.2, 0.2))
            .and_then(|_| slave.get_real(&outs, &mut cmd));
        if let Err(e) = r {
            failed.get_or_insert(e);
        }
        k += 1;
    });
    match failed {
        Some(e) => Err(e.into()),
        None => Ok(us),
    }
}

/// Runs every measurement; `bridge` includes the zenoh round trip.
pub fn measure(steps: usize, bridge: bool) -> anyhow::Result<BenchReport> {
    let (drl_step_us, drl_memory_mb, _) = learner(Scheme::Ind, steps)?;
    let (drl_neash_step_us, ..) = learner(Scheme::NeASh, steps)?;
    let (drl_cosh_step_us, ..) = learner(Scheme::CoSh, steps)?;
    let (crl_step_us, crl_memory_mb, crl_weights_mb) = learner(Scheme::Crl, (steps / 10).max(500))?;
    let plant_step_us = plant_step(steps)?;
    let mut native = NativeInstance::<ControllerModel>::new("bench-native", None)?;
    let native_step_us = controller_steps(&mut native, steps)?;
    let fmu_step_us = match fmu_dir() {
        Ok(dir) => {
            let fmu = Fmu::load(&dir.path().join("DrlController.fmu"))?;
            let mut inst = fmu.instantiate("bench-fmu", false, false)?;
            Some(controller_steps(&mut inst, steps)?)
        }
        Err(e) => {
            eprintln!("skipping fmu_over_native: {e:#}");
            None
        }
    };
    // A private meeting point, movable for machines where it is taken.
    let endpoint =
        link::session::endpoint_from_env().unwrap_or_else(|| "tcp/127.0.0.1:27447".to_owned());
    let (rtt, restart) = if bridge {
        (
            Some(link::rtt::measure_bridge_rtt(2000, &endpoint)?),
            Some(link::rtt::measure_restart_to_walk(20, 20, &endpoint)?),
        )
    } else {
        (None, None)
    };
    Ok(BenchReport {
        drl_step_us,
        drl_neash_step_us,
        drl_cosh_step_us,
        crl_step_us,
        crl_over_drl: crl_step_us / drl_step_us,
        drl_memory_mb,
        crl_memory_mb,
        crl_weights_mb,
        plant_step_us,
        fmu_step_us,
        native_step_us,
        fmu_over_native: fmu_step_us.map(|f| f / native_step_us),
        bridge_rtt_p50_us: rtt.as_ref().map(|r| r.p50_us),
        bridge_rtt_p99_us: rtt.as_ref().map(|r| r.p99_us),
        restart_to_walk_p50_ms: restart.as_ref().map(|r| r.p50_us / 1000.0),
        restart_to_walk_max_ms: restart.as_ref().map(|r| r.max_us / 1000.0),
    })
}

fn fmu_dir() -> anyhow::Result<tempfile::TempDir> {
    let dir = tempfile::tempdir()?;
    experiment::pack::pack_stored(dir.path())?;
    Ok(dir)
}

/// `naodrl bench`.
pub fn bench(json: bool, steps: usize, bridge: bool) -> anyhow::Result<()> {
    let r = measure(steps, bridge)?;
    if json {
        println!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    let opt = |x: Option<f64>| x.map_or("-".to_owned(), |v| format!("{v:.3}"));
    println!("naodrl bench ({steps} steps per figure, medians of 50-step batches)");
    println!(
        "  DRL step (Ind)          {:>10.3} us   paper 4420 us",
        r.drl_step_us
    );
    println!("  DRL step (NeASh)        {:>10.3} us", r.drl_neash_step_us);
    println!("  DRL step (CoSh)         {:>10.3} us", r.drl_cosh_step_us);
    println!(
        "  CRL step                {:>10.3} us   paper 304720 us",
        r.crl_step_us
    );
    println!(
        "  CRL / DRL               {:>10.1}      paper 68.9",
        r.crl_over_drl
    );
    println!(
        "  DRL memory              {:>10.3} MB   paper 0.82 MB",
        r.drl_memory_mb
    );
    println!(
        "  CRL memory              {:>10.3} MB   paper 70 MB (weights {:.3} MB)",
        r.crl_memory_mb, r.crl_weights_mb
    );
    println!("  plant step              {:>10.3} us", r.plant_step_us);
    println!("  controller doStep FMU   {:>10} us", opt(r.fmu_step_us));
    println!("  controller doStep native{:>10.3} us", r.native_step_us);
    println!("  FMU / native            {:>10}", opt(r.fmu_over_native));
    println!(
        "  bridge RTT p50          {:>10} us",
        opt(r.bridge_rtt_p50_us)
    );
    println!(
        "  bridge RTT p99          {:>10} us",
        opt(r.bridge_rtt_p99_us)
    );
    println!(
        "  restart to walk p50     {:>10} ms",
        opt(r.restart_to_walk_p50_ms)
    );
    println!(
        "  restart to walk max     {:>10} ms",
        opt(r.restart_to_walk_max_ms)
    );
    Ok(())
}
