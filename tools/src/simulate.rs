//! `naodrl simulate`: any FMI 2.0 co-simulation FMU alone, as fmpy's `simulate_fmu` does it:
//! outputs sampled after initialization and after every step, communication points at
//! `start + k h` (never a running sum) and a last short step to a stop time off that grid,
//! inputs from a CSV held from one row to the next (our models' inputs are discrete; a
//! continuous Real input is interpolated linearly, as fmpy does). A discarded step ends the run
//! at the time the FMU says it reached (`fmi2LastSuccessfulTime`).

use std::io::Write;
use std::path::Path;

use anyhow::{anyhow, bail, Context};
use fmi2::{Fmu, Slave, VarType};

use experiment::master::{set_params, VarMap};
use experiment::scenario::Value;

pub use crate::cli::SimulateArgs;

/// One input column: its variable and samples.
struct InputColumn {
    vr: u32,
    ty: VarType,
    continuous: bool,
    values: Vec<f64>,
}

/// An input table: times and columns.
struct Inputs {
    times: Vec<f64>,
    columns: Vec<InputColumn>,
}

impl Inputs {
    fn read(path: &Path, fmu: &Fmu) -> anyhow::Result<Inputs> {
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_path(path)
            .with_context(|| format!("reading {}", path.display()))?;
        let headers = reader.headers()?.clone();
        if headers.get(0).map(str::trim) != Some("time") {
            bail!("{}: the first column must be `time`", path.display());
        }
        let md = fmu.model_description();
        let mut columns = Vec::new();
        for name in headers.iter().skip(1) {
            let name = name.trim();
            let var = md
                .variable(name)
                .ok_or_else(|| anyhow!("{}: the FMU has no variable {name}", path.display()))?;
            if var.causality != "input" {
                bail!(
                    "{}: {name} is not an input (it is {})",
                    path.display(),
                    var.causality
                );
            }
            columns.push(InputColumn {
                vr: var.value_reference,
                ty: var
                    .var_type()
                    .ok_or_else(|| anyhow!("{name} has no type"))?,
                continuous: var.variability == "continuous",
                values: Vec::new(),
            });
        }
        let mut times = Vec::new();
        for (row, record) in reader.records().enumerate() {
            let record = record?;
            let line = row + 2;
            let cell = |i: usize| -> anyhow::Result<f64> {
                let text = record.get(i).unwrap_or("").trim();
                let x = match text {
                    "true" => 1.0,
                    "false" => 0.0,
                    _ => text.parse::<f64>().map_err(|_| {
                        anyhow!("{} line {line}: \"{text}\" is not a number", path.display())
                    })?,
                };
                if !x.is_finite() {
                    bail!("{} line {line}: {text} is not finite", path.display());
                }
                Ok(x)
            };
            let t = cell(0)?;
            if times.last().is_some_and(|&prev| t < prev) {
                bail!("{} line {line}: time goes backwards", path.display());
            }
            times.push(t);
            for (i, column) in columns.iter_mut().enumerate() {
                column.values.push(cell(i + 1)?);
            }
        }
        if times.is_empty() {
            bail!("{}: no rows", path.display());
        }
        Ok(Inputs { times, columns })
    }

    /// Sets every input to its value at `t`.
    fn apply(&self, slave: &mut dyn Slave, t: f64) -> anyhow::Result<()> {
        let eps = 1e-9 * t.abs().max(1.0);
        let k = self
            .times
            .partition_point(|&ti| ti <= t + eps)
            .saturating_sub(1);
        for c in &self.columns {
            let mut x = c.values[k];
            if c.continuous && k + 1 < self.times.len() && t > self.times[k] {
                let (t0, t1) = (self.times[k], self.times[k + 1]);
                if t1 > t0 {
                    x += (c.values[k + 1] - x) * (t - t0) / (t1 - t0);
                }
            }
            match c.ty {
                VarType::Real => slave.set_real(&[c.vr], &[x])?,
                VarType::Integer => slave.set_integer(&[c.vr], &[x as i32])?,
                VarType::Boolean => slave.set_boolean(&[c.vr], &[x != 0.0])?,
                VarType::String => bail!("string inputs are not supported"),
            }
        }
        Ok(())
    }
}

/// Parses a NAME=VALUE start value against the FMU's variables.
fn parse_set(spec: &str, vars: &VarMap) -> anyhow::Result<(String, Value)> {
    let (name, text) = spec
        .split_once('=')
        .ok_or_else(|| anyhow!("--set {spec}: expected NAME=VALUE"))?;
    let (_, ty) = vars
        .get(name)
        .ok_or_else(|| anyhow!("--set {spec}: the FMU has no variable {name}"))?;
    let bad = || anyhow!("--set {spec}: not a {}", ty.name());
    let value = match ty {
        VarType::Real => Value::Real(text.parse().map_err(|_| bad())?),
        // An Enumeration takes its item's name as well as its number.
        VarType::Integer => match text.parse() {
            Ok(i) => Value::Int(i),
            Err(_) => {
                vars.item_value(name, text)?;
                Value::Text(text.to_owned())
            }
        },
        VarType::Boolean => Value::Bool(match text {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => return Err(bad()),
        }),
        VarType::String => Value::Text(text.to_owned()),
    };
    Ok((name.to_owned(), value))
}

/// `naodrl simulate`.
pub fn simulate(args: &SimulateArgs) -> anyhow::Result<()> {
    let h = args.step_size;
    if !(h > 0.0 && h.is_finite() && args.stop_time >= args.start_time) {
        bail!("need a positive step size and stop time >= start time");
    }
    let fmu = Fmu::load(&args.fmu)?;
    let md = fmu.model_description();
    let vars = VarMap::from_description(md);
    let sets = args
        .set
        .iter()
        .map(|s| parse_set(s, &vars))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let inputs = match &args.input {
        Some(path) => Some(Inputs::read(path, &fmu)?),
        None => None,
    };
    let outputs: Vec<(String, u32, VarType)> = md
        .variables()
        .iter()
        .filter(|v| v.causality == "output")
        .filter_map(|v| Some((v.name.clone(), v.value_reference, v.var_type()?)))
        .collect();
    let mut inst = fmu.instantiate("simulate", false, false)?;
    inst.setup_experiment(None, args.start_time, Some(args.stop_time))?;
    inst.enter_initialization_mode()?;
    set_params(&mut inst, &vars, &sets)?;
    if let Some(i) = &inputs {
        i.apply(&mut inst, args.start_time)?;
    }
    inst.exit_initialization_mode()?;

    let file = std::fs::File::create(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut out = std::io::BufWriter::with_capacity(1 << 18, file);
    write!(out, "time")?;
    for (name, ..) in &outputs {
        write!(out, ",{name}")?;
    }
    writeln!(out)?;
    let mut cols = Columns::new(&outputs);
    let grid = Grid::new(args.start_time, args.stop_time, h);
    let mut t = args.start_time;
    sample(&mut inst, &mut cols, t, &mut out)?;
    for k in 1..=grid.points() {
        if let Some(i) = &inputs {
            i.apply(&mut inst, t)?;
        }
        let next = grid.time(k);
        if inst.do_step(t, next - t)? == fmi2::StepOutcome::Discarded {
            let reached = inst.last_successful_time()?;
            let why = if inst.terminated()? {
                "and asks to terminate"
            } else {
                "without asking to terminate"
            };
            eprintln!(
                "the FMU discarded the step from t = {t} to {next}: it reached t = {reached} {why}"
            );
            sample(&mut inst, &mut cols, reached, &mut out)?;
            break;
        }
        t = next;
        sample(&mut inst, &mut cols, t, &mut out)?;
    }
    out.flush()?;
    inst.terminate()?;
    Ok(())
}

/// The communication points: `start + k h` up to the stop time, and the stop time itself when
/// it is off that grid (a last, shorter step, as fmpy takes).
#[derive(Debug, Clone, Copy)]
struct Grid {
    start: f64,
    stop: f64,
    h: f64,
    /// Full steps that fit (within a tolerance).
    full: u64,
    /// A last short step to `stop` follows the full ones.
    partial: bool,
}

impl Grid {
    fn new(start: f64, stop: f64, h: f64) -> Grid {
        let tol = 1e-9 * stop.abs().max(1.0);
        let full = ((stop - start) / h + 1e-9).floor() as u64;
        let partial = start + full as f64 * h < stop - tol;
        Grid {
            start,
            stop,
            h,
            full,
            partial,
        }
    }

    /// The number of points after the start.
    fn points(&self) -> u64 {
        self.full + u64::from(self.partial)
    }

    /// Point `k` (1-based).
    fn time(&self, k: u64) -> f64 {
        if k > self.full {
            self.stop
        } else {
            self.start + k as f64 * self.h
        }
    }
}

/// A CSV field: quoted (with doubled quotes) when it holds a comma, a quote or a line break.
fn csv_field(text: &str) -> std::borrow::Cow<'_, str> {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\"")).into()
    } else {
        text.into()
    }
}

/// The outputs, and per type the value references in column order, so that a row takes one
/// `fmi2GetReal` (one each for Integer and Boolean) instead of one call per column.
struct Columns {
    types: Vec<VarType>,
    reals: Vec<u32>,
    ints: Vec<u32>,
    bools: Vec<u32>,
    strings: Vec<u32>,
    r: Vec<f64>,
    i: Vec<i32>,
    b: Vec<bool>,
    /// The row being written.
    line: Vec<u8>,
}

impl Columns {
    fn new(outputs: &[(String, u32, VarType)]) -> Columns {
        let of = |ty: VarType| -> Vec<u32> {
            outputs.iter().filter(|o| o.2 == ty).map(|o| o.1).collect()
        };
        let (reals, ints, bools) = (
            of(VarType::Real),
            of(VarType::Integer),
            of(VarType::Boolean),
        );
        Columns {
            types: outputs.iter().map(|o| o.2).collect(),
            r: vec![0.0; reals.len()],
            i: vec![0; ints.len()],
            b: vec![false; bools.len()],
            line: Vec::new(),
            strings: of(VarType::String),
            reals,
            ints,
            bools,
        }
    }
}

/// Writes one CSV row of outputs at `t`, built in `cols.line` and written at once.
fn sample(
    inst: &mut dyn Slave,
    cols: &mut Columns,
    t: f64,
    out: &mut impl Write,
) -> anyhow::Result<()> {
    if !cols.reals.is_empty() {
        inst.get_real(&cols.reals, &mut cols.r)?;
    }
    if !cols.ints.is_empty() {
        inst.get_integer(&cols.ints, &mut cols.i)?;
    }
    if !cols.bools.is_empty() {
        inst.get_boolean(&cols.bools, &mut cols.b)?;
    }
    let strings = if cols.strings.is_empty() {
        Vec::new()
    } else {
        inst.get_string(&cols.strings)?
    };
    let line = &mut cols.line;
    line.clear();
    shortest::write(line, t);
    let (mut r, mut i, mut b, mut s) = (0, 0, 0, 0);
    for ty in &cols.types {
        line.push(b',');
        match ty {
            VarType::Real => {
                shortest::write(line, cols.r[r]);
                r += 1;
            }
            VarType::Integer => {
                line.extend_from_slice(itoa::Buffer::new().format(cols.i[i]).as_bytes());
                i += 1;
            }
            VarType::Boolean => {
                line.push(b'0' + u8::from(cols.b[b]));
                b += 1;
            }
            VarType::String => {
                let x = strings.get(s).map_or("", String::as_str);
                line.extend_from_slice(csv_field(x).as_bytes());
                s += 1;
            }
        }
    }
    line.push(b'\n');
    out.write_all(line)?;
    Ok(())
}
