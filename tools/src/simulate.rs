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

use crate::master::{set_params, VarMap};
use crate::scenario::Value;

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
    let mut out = std::io::BufWriter::new(file);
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
            strings: of(VarType::String),
            reals,
            ints,
            bools,
        }
    }
}

/// Writes one CSV row of outputs at `t`.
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
    write_real(out, t)?;
    let (mut r, mut i, mut b, mut s) = (0, 0, 0, 0);
    for ty in &cols.types {
        match ty {
            VarType::Real => {
                write!(out, ",")?;
                write_real(out, cols.r[r])?;
                r += 1;
            }
            VarType::Integer => {
                write!(out, ",{}", cols.i[i])?;
                i += 1;
            }
            VarType::Boolean => {
                write!(out, ",{}", u8::from(cols.b[b]))?;
                b += 1;
            }
            VarType::String => {
                let x = strings.get(s).map_or("", String::as_str);
                write!(out, ",{}", csv_field(x))?;
                s += 1;
            }
        }
    }
    writeln!(out)?;
    Ok(())
}

/// Writes `x` as the shortest decimal that reads back to the same double: Rust's shortest
/// round-trip digits (the same for `{}` and `{:e}`), placed plainly (`0.25`, `1500`) or with
/// an exponent (`2.2250738585072014e-308`, `1e-7`, `1e300`), whichever is shorter, plainly
/// on a tie. `{}` alone never uses an exponent: the smallest normal double took 326
/// characters. Zero, infinities and NaN as `{}` writes them.
pub fn write_real(out: &mut impl Write, x: f64) -> std::io::Result<()> {
    if x == 0.0 || !x.is_finite() {
        return write!(out, "{x}");
    }
    let mut buf = Exp::default();
    std::fmt::Write::write_fmt(&mut buf, format_args!("{x:e}")).expect("25 bytes hold a double");
    let text = &buf.bytes[..buf.len];
    let e_at = text.iter().position(|&b| b == b'e').expect("an exponent");
    let (mantissa, exponent) = (&text[..e_at], &text[e_at..]);
    let negative = mantissa[0] == b'-';
    let e: i32 = std::str::from_utf8(&exponent[1..])
        .ok()
        .and_then(|s| s.parse().ok())
        .expect("an integer exponent");
    let mut digits = [0u8; 17];
    let mut n = 0;
    for &b in mantissa.iter().filter(|b| b.is_ascii_digit()) {
        digits[n] = b;
        n += 1;
    }
    let (digits, n) = (&digits[..n], n as i32);
    // Plain: d.ddd shifted by e; leading "0." and zeros below 1, trailing zeros above.
    let plain = if e >= 0 {
        (e + 1).max(n) + i32::from(n > e + 1)
    } else {
        1 + 1 + (-e - 1) + n
    };
    if plain > text.len() as i32 - i32::from(negative) {
        return out.write_all(text);
    }
    // The plain form from the same digits (what `{}` writes), without formatting again.
    let mut line = [0u8; 40];
    let mut k = 0;
    let mut put = |b: u8| {
        line[k] = b;
        k += 1;
    };
    if negative {
        put(b'-');
    }
    if e >= 0 {
        let int = (e + 1) as usize;
        for i in 0..int.max(digits.len()) {
            if i == int {
                put(b'.');
            }
            put(digits.get(i).copied().unwrap_or(b'0'));
        }
    } else {
        put(b'0');
        put(b'.');
        (0..-e - 1).for_each(|_| put(b'0'));
        digits.iter().for_each(|&d| put(d));
    }
    out.write_all(&line[..k])
}

/// A stack buffer for one `{:e}` double (at most 24 bytes: `-d.dddddddddddddddde-308`).
#[derive(Default)]
struct Exp {
    bytes: [u8; 32],
    len: usize,
}

impl std::fmt::Write for Exp {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        self.bytes
            .get_mut(self.len..end)
            .ok_or(std::fmt::Error)?
            .copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::write_real;

    fn text(x: f64) -> String {
        let mut v = Vec::new();
        write_real(&mut v, x).unwrap();
        String::from_utf8(v).unwrap()
    }

    /// The shorter of the two forms, and always the same double back.
    #[test]
    fn shortest_text_that_reads_back() {
        let cases = [
            (0.25, "0.25"),
            (1500.0, "1500"),
            (-0.1, "-0.1"),
            (1e-7, "1e-7"),
            (0.001, "1e-3"),
            (0.01, "0.01"),
            (1e-5, "1e-5"),
            (123456.0, "123456"),
            (1e21, "1e21"),
            (1.5e300, "1.5e300"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
            (-5e-324, "-5e-324"),
            (0.0, "0"),
            (-0.0, "-0"),
            (f64::INFINITY, "inf"),
        ];
        for (x, want) in cases {
            assert_eq!(text(x), want, "{x:e}");
        }
        assert_eq!(text(f64::NAN), "NaN");
        let mut bits = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..100_000 {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            let x = f64::from_bits(bits);
            if !x.is_finite() {
                continue;
            }
            let t = text(x);
            assert_eq!(t.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{t}");
            let (plain, exp) = (format!("{x}"), format!("{x:e}"));
            assert!(t == plain || t == exp, "{t} is neither {plain} nor {exp}");
            assert!(t.len() <= plain.len().min(exp.len()));
        }
    }
}
