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
    write_real(line, t);
    let (mut r, mut i, mut b, mut s) = (0, 0, 0, 0);
    for ty in &cols.types {
        line.push(b',');
        match ty {
            VarType::Real => {
                write_real(line, cols.r[r]);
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

/// Appends `x` as the shortest decimal that reads back to the same double: the shortest
/// round-trip digits (ryu's, which std's `{}` and `{:e}` also print), placed plainly (`0.25`,
/// `1500`) or with an exponent (`2.2250738585072014e-308`, `1e-7`, `1e300`), whichever is
/// shorter, plainly on a tie. `{}` alone never uses an exponent: the smallest normal double
/// took 326 characters. Zero, infinities and NaN as `{}` writes them. ryu is about five
/// times cheaper than std's formatting, which was half of a simulation's instructions.
pub fn write_real(line: &mut Vec<u8>, x: f64) {
    if x == 0.0 || !x.is_finite() {
        let text: &[u8] = match x {
            0.0 if x.is_sign_negative() => b"-0",
            0.0 => b"0",
            f64::INFINITY => b"inf",
            f64::NEG_INFINITY => b"-inf",
            _ => b"NaN",
        };
        line.extend_from_slice(text);
        return;
    }
    let mut ryu = ryu::Buffer::new();
    let text = ryu.format_finite(x).as_bytes();
    if let Some((n, e)) = plain_fraction(text) {
        if !may_tie(x, n, e) {
            line.extend_from_slice(text);
            return;
        }
    }
    let mut d = Digits::read(text);
    if may_tie(x, d.n, d.e) {
        d = Digits::read(format!("{x:e}").as_bytes());
    }
    d.write(line);
}

/// Whether two shortest decimals of n digits, the first at 10^e, can be equally near `x`
/// (3155531297364.28125): ryu then takes the even one, std the other, and std's are kept,
/// so that the text stays what earlier versions wrote (the reference trajectories compare
/// text). That needs 16 or 17 digits and an exact decimal of at most 18, so at most 17 - e
/// binary fraction digits; ordinary values have some 50 and never get there.
fn may_tie(x: f64, n: usize, e: i32) -> bool {
    n >= 16 && -lowest_bit(x) <= 17 - e
}

/// ryu's text when it already is the form [`write_real`] writes, a fraction with one digit or
/// more before the point (`123.45`, `-0.123`; not `0.0123`, `1500.0` nor an exponent form, which
/// can be longer than the other form): its significant digits and the exponent of the first.
fn plain_fraction(text: &[u8]) -> Option<(usize, i32)> {
    let t = text.strip_prefix(b"-").unwrap_or(text);
    if t.contains(&b'e') || t.ends_with(b".0") || t.starts_with(b"0.0") {
        return None;
    }
    let point = t.iter().position(|&b| b == b'.')?;
    Some(match t[0] {
        b'0' => (t.len() - 2, -1),
        _ => (t.len() - 1, point as i32 - 1),
    })
}

/// The power of two of the lowest set bit of a finite, non-zero double (x = odd * 2^p).
fn lowest_bit(x: f64) -> i32 {
    let bits = x.to_bits();
    let (biased, fraction) = (((bits >> 52) & 0x7ff) as i32, bits & ((1 << 52) - 1));
    let (mantissa, p) = match biased {
        0 => (fraction, -1074),
        _ => (fraction | 1 << 52, biased - 1075),
    };
    p + mantissa.trailing_zeros() as i32
}

/// The significant digits of a finite, non-zero double's decimal text and the exponent `e` of
/// the first (x = d.ddd * 10^e).
struct Digits {
    negative: bool,
    all: [u8; 24],
    first: usize,
    n: usize,
    e: i32,
}

impl Digits {
    /// From `[-]123.45`, `[-]0.00123`, `[-]1500.0`, `[-]1e-7` or `[-]1.5e300` (ryu's forms;
    /// std's `{:e}` is the last two).
    fn read(text: &[u8]) -> Digits {
        let (negative, text) = match text.split_first() {
            Some((b'-', rest)) => (true, rest),
            _ => (false, text),
        };
        let (mantissa, mut e) = match text.iter().position(|&b| b == b'e') {
            Some(at) => {
                let (sign, exp) = match &text[at + 1..] {
                    [b'-', exp @ ..] => (-1, exp),
                    exp => (1, exp),
                };
                let exp = exp.iter().fold(0, |e, &d| 10 * e + i32::from(d - b'0'));
                (&text[..at], sign * exp)
            }
            None => (text, 0),
        };
        let mut all = [0u8; 24];
        let (mut len, mut point) = (0, None);
        for &b in mantissa {
            if b == b'.' {
                point = Some(len);
            } else {
                all[len] = b;
                len += 1;
            }
        }
        let first = all[..len].iter().take_while(|&&d| d == b'0').count();
        let trail = all[first..len]
            .iter()
            .rev()
            .take_while(|&&d| d == b'0')
            .count();
        e += point.unwrap_or(len) as i32 - 1 - first as i32;
        Digits {
            negative,
            all,
            first,
            n: len - first - trail,
            e,
        }
    }

    /// Appends the shorter of the plain and the exponent form, the plain one on a tie.
    fn write(&self, line: &mut Vec<u8>) {
        let (digits, e) = (&self.all[self.first..self.first + self.n], self.e);
        let n = self.n as i32;
        // Plain: d.ddd shifted by e; leading "0." and zeros below 1, trailing zeros above.
        let plain = if e >= 0 {
            (e + 1).max(n) + i32::from(n > e + 1)
        } else {
            1 + 1 + (-e - 1) + n
        };
        let mut exp = itoa::Buffer::new();
        let exp = exp.format(e).as_bytes();
        let exponent = n + i32::from(n > 1) + 1 + exp.len() as i32;
        if self.negative {
            line.push(b'-');
        }
        if plain > exponent {
            line.push(digits[0]);
            if n > 1 {
                line.push(b'.');
                line.extend_from_slice(&digits[1..]);
            }
            line.push(b'e');
            line.extend_from_slice(exp);
        } else if e >= 0 {
            let int = (e + 1) as usize;
            if digits.len() > int {
                line.extend_from_slice(&digits[..int]);
                line.push(b'.');
                line.extend_from_slice(&digits[int..]);
            } else {
                line.extend_from_slice(digits);
                line.resize(line.len() + int - digits.len(), b'0');
            }
        } else {
            line.extend_from_slice(b"0.");
            line.resize(line.len() + (-e - 1) as usize, b'0');
            line.extend_from_slice(digits);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::write_real;

    fn text(x: f64) -> String {
        let mut v = b"a,".to_vec();
        write_real(&mut v, x);
        String::from_utf8(v[2..].to_vec()).unwrap()
    }

    /// The shorter of std's two forms (the plain one on a tie), and always the same double
    /// back.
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
            // 3155531297364.28125 and 781751276905481.25, halfway between two shortest
            // decimals: std's one, not ryu's even one.
            (100_977_001_515_657.0 / 32.0, "3155531297364.2813"),
            (3_127_005_107_621_925.0 / 4.0, "781751276905481.3"),
        ];
        for (x, want) in cases {
            assert_eq!(text(x), want, "{x:e}");
        }
        assert_eq!(text(f64::NAN), "NaN");
        let check = |x: f64| {
            let t = text(x);
            assert_eq!(t.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{t}");
            let (plain, exp) = (format!("{x}"), format!("{x:e}"));
            let want = if plain.len() <= exp.len() { plain } else { exp };
            assert_eq!(t, want, "{x:e}");
        };
        let mut bits = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..100_000 {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            let x = f64::from_bits(bits);
            if x.is_finite() && x != 0.0 {
                check(x);
            }
            // The magnitudes of a simulation's values, where ryu writes its plain forms.
            let m = (bits >> 11) as f64 / (1u64 << 53) as f64;
            check(m * 10f64.powi((bits % 40) as i32 - 12));
            check((bits % 100_000) as f64 - 50_000.0);
            check((bits % 100_000) as f64 / 100.0);
        }
    }
}
