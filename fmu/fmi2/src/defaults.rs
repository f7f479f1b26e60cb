//! Start values an FMU carries for itself: a file in its `resources/` folder that the glue
//! applies at `fmi2Instantiate`, before any master sets anything, and the matching start
//! values in `modelDescription.xml`.
//!
//! It lets a packaged FMU run a chosen configuration in a master that applies no parameters
//! (fmpy's SSP master reads an SSD's ParameterBindings but does not apply them): the values
//! are the FMU's own defaults, and a master that does set parameters still overrides them.
//!
//! The file has one `name = value` line per parameter (`#` starts a comment line): a Real or
//! Integer as a number, an Enumeration as its item name, a Boolean as `true` or `false`, a
//! String as the rest of the line after the one space that follows `=`.

use crate::md_write::TableError;
use crate::values::Values;
use crate::variable::{Causality, Start, VarType, Variable};

/// The file's name inside `resources/`.
pub const START_VALUES_FILE: &str = "start-values.txt";

/// `vars` with the start values of `starts` (parameters only; an unknown name, a value of the
/// wrong type or a String with a line break is an error).
pub fn with_starts(
    mut vars: Vec<Variable>,
    starts: &[(String, Start)],
) -> Result<Vec<Variable>, TableError> {
    for (name, start) in starts {
        let var = vars
            .iter_mut()
            .find(|v| v.name == *name && v.causality == Causality::Parameter)
            .ok_or_else(|| TableError(format!("no parameter \"{name}\"")))?;
        let start = match (var.var_type, start) {
            (VarType::Real, Start::Integer(i)) => Start::Real(f64::from(*i)),
            (_, s) => s.clone(),
        };
        if start.var_type() != var.var_type {
            return Err(TableError(format!(
                "parameter \"{name}\" is {}, not {start:?}",
                var.var_type.name()
            )));
        }
        if matches!(&start, Start::String(s) if s.contains(['\n', '\r'])) {
            return Err(TableError(format!(
                "parameter \"{name}\": a start value cannot hold a line break"
            )));
        }
        var.start = Some(start);
    }
    Ok(vars)
}

/// The start-values file of `starts`, whose names and types `vars` checks.
pub fn start_values_text(
    vars: &[Variable],
    starts: &[(String, Start)],
) -> Result<String, TableError> {
    let vars = with_starts(vars.to_vec(), starts)?;
    let mut out =
        String::from("# start values of this FMU's parameters, applied at fmi2Instantiate\n");
    for (name, _) in starts {
        let var = vars
            .iter()
            .find(|v| v.name == *name)
            .expect("checked above");
        let text = match (&var.start, &var.enumeration) {
            (Some(Start::Integer(i)), Some(e)) => e.item(*i).unwrap_or_default().to_owned(),
            (Some(Start::Real(x)), _) => format!("{x:?}"),
            (Some(Start::Integer(i)), None) => i.to_string(),
            (Some(Start::Boolean(b)), _) => b.to_string(),
            (Some(Start::String(s)), _) => s.clone(),
            (None, _) => continue,
        };
        out.push_str(&format!("{name} = {text}\n"));
    }
    Ok(out)
}

/// Applies a start-values file to `values` as the master would set the parameters before
/// initialization (same checks); `Err` names the line.
pub(crate) fn apply(values: &mut Values, text: &str) -> Result<(), String> {
    for (k, line) in text.lines().enumerate() {
        let at = |m: String| format!("{START_VALUES_FILE} line {}: {m}", k + 1);
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let (name, value) = line
            .split_once('=')
            .ok_or_else(|| at("expected name = value".into()))?;
        // One space after `=` separates; a String keeps every character after it.
        let (name, value) = (name.trim(), value.strip_prefix(' ').unwrap_or(value));
        let var = values
            .variables()
            .iter()
            .find(|v| v.name == name && v.causality == Causality::Parameter)
            .ok_or_else(|| at(format!("no parameter \"{name}\"")))?;
        let vr = var.vr;
        let bad = || {
            at(format!(
                "\"{value}\" is not a value of {} \"{name}\"",
                var.var_type.name()
            ))
        };
        match var.var_type {
            VarType::Real => {
                let x: f64 = value.trim().parse().map_err(|_| bad())?;
                values.set_reals_checked(&[vr], &[x], false).map_err(at)?;
            }
            VarType::Integer => {
                let text = value.trim();
                let i = match (&var.enumeration, text.parse::<i32>()) {
                    (_, Ok(i)) => i,
                    (Some(e), Err(_)) => e.value_of(text).ok_or_else(bad)?,
                    (None, Err(_)) => return Err(bad()),
                };
                values
                    .set_integers_checked(&[vr], &[i], false)
                    .map_err(at)?;
            }
            VarType::Boolean => {
                let b = match value.trim() {
                    "true" => true,
                    "false" => false,
                    _ => return Err(bad()),
                };
                values
                    .set_booleans_checked(&[vr], |_| b, false)
                    .map_err(at)?;
            }
            VarType::String => {
                let s = std::ffi::CString::new(value).map_err(|_| bad())?;
                values
                    .set_strings_checked(&[vr], &[s.as_c_str()], false)
                    .map_err(at)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::values::{BooleanRef, IntegerRef, RealRef, StringRef};

    fn table() -> Vec<Variable> {
        vec![
            Variable::real("k", 0).parameter().start(2.0).min(0.0),
            Variable::enumeration("mode", 0, "Mode", &["off", "on"]).parameter(),
            Variable::boolean("flag", 0).parameter(),
            Variable::string("label", 0).parameter().start("x"),
            Variable::real("y", 1).output(),
        ]
    }

    #[test]
    fn a_written_file_applies_back_to_the_same_values() {
        let starts = vec![
            ("k".to_owned(), Start::Real(0.1)),
            ("mode".to_owned(), Start::Integer(2)),
            ("flag".to_owned(), Start::Boolean(true)),
            ("label".to_owned(), Start::String(" a = b ".into())),
        ];
        let text = start_values_text(&table(), &starts).unwrap();
        assert!(text.contains("mode = on\n"), "{text}");
        let mut v = Values::new(table()).unwrap();
        apply(&mut v, &text).unwrap();
        assert_eq!(v.real(RealRef(0)), 0.1);
        assert_eq!((v.integer(IntegerRef(0)), v.item(IntegerRef(0))), (2, "on"));
        assert!(v.boolean(BooleanRef(0)));
        assert_eq!(v.string(StringRef(0)), " a = b ");
        let described = with_starts(table(), &starts).unwrap();
        assert_eq!(described[0].start, Some(Start::Real(0.1)));
    }

    #[test]
    fn bad_lines_are_errors_that_name_the_line() {
        let mut v = Values::new(table()).unwrap();
        let e = apply(&mut v, "# ok\nk = -1\n").unwrap_err();
        assert!(e.contains("line 2") && e.contains("outside"), "{e}");
        let e = apply(&mut v, "y = 1\n").unwrap_err();
        assert!(e.contains("no parameter \"y\""), "{e}");
        let e = apply(&mut v, "mode = maybe\n").unwrap_err();
        assert!(e.contains("not a value"), "{e}");
        assert!(with_starts(table(), &[("k".into(), Start::Boolean(true))]).is_err());
    }
}
