//! Start values an FMU carries for itself: a file in its `resources/` folder that the glue
//! applies at `fmi2Instantiate`, before any master sets anything, and the matching start
//! values in `modelDescription.xml`.
//!
//! It lets a packaged FMU run a chosen configuration in a master that applies no parameters
//! (fmpy's SSP master reads an SSD's ParameterBindings but does not apply them): the values
//! are the FMU's own defaults, and a master that does set parameters still overrides them.
//!
//! The file is TOML, one `name = value` key per parameter: a Real or Integer as a number, an
//! Enumeration as its item name (a string), a Boolean as `true` or `false`, a String as a
//! string. The FMU's binary and this file are packed together, so the file needs no version.

use toml::Value;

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
    let mut table = toml::Table::new();
    for (name, _) in starts {
        let var = vars
            .iter()
            .find(|v| v.name == *name)
            .expect("checked above");
        let value = match (&var.start, &var.enumeration) {
            (Some(Start::Integer(i)), Some(e)) => Value::from(e.item(*i).unwrap_or_default()),
            (Some(Start::Real(x)), _) => Value::Float(*x),
            (Some(Start::Integer(i)), None) => Value::Integer(i64::from(*i)),
            (Some(Start::Boolean(b)), _) => Value::Boolean(*b),
            (Some(Start::String(s)), _) => Value::from(s.as_str()),
            (None, _) => continue,
        };
        table.insert(name.clone(), value);
    }
    let text = toml::to_string(&table).map_err(|e| TableError(e.to_string()))?;
    Ok(format!(
        "# start values of this FMU's parameters, applied at fmi2Instantiate\n{text}"
    ))
}

/// Applies a start-values file to `values` as the master would set the parameters before
/// initialization (same checks); `Err` names the file and the line or the parameter.
pub(crate) fn apply(values: &mut Values, text: &str) -> Result<(), String> {
    let table: toml::Table = text
        .parse()
        .map_err(|e| format!("{START_VALUES_FILE}: {e}"))?;
    for (name, value) in &table {
        let at = |m: String| format!("{START_VALUES_FILE}: {name}: {m}");
        let var = values
            .variables()
            .iter()
            .find(|v| v.name == *name && v.causality == Causality::Parameter)
            .ok_or_else(|| at(format!("no parameter \"{name}\"")))?;
        let (vr, var_type) = (var.vr, var.var_type);
        let bad = || at(format!("{value} is not a value of {}", var_type.name()));
        match (var_type, value) {
            (VarType::Real, Value::Float(x)) => {
                values.set_reals_checked(&[vr], &[*x], false).map(drop)
            }
            (VarType::Real, Value::Integer(i)) => values
                .set_reals_checked(&[vr], &[*i as f64], false)
                .map(drop),
            (VarType::Integer, Value::Integer(i)) => {
                let i = i32::try_from(*i).map_err(|_| bad())?;
                values.set_integers_checked(&[vr], &[i], false)
            }
            (VarType::Integer, Value::String(item)) => {
                let e = var.enumeration.as_ref().ok_or_else(bad)?;
                let i = e.value_of(item).ok_or_else(bad)?;
                values.set_integers_checked(&[vr], &[i], false)
            }
            (VarType::Boolean, Value::Boolean(b)) => {
                values.set_booleans_checked(&[vr], |_| *b, false)
            }
            (VarType::String, Value::String(s)) => {
                let s = std::ffi::CString::new(s.as_str()).map_err(|_| bad())?;
                values.set_strings_checked(&[vr], &[s.as_c_str()], false)
            }
            _ => return Err(bad()),
        }
        .map_err(at)?;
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
        assert!(text.contains("mode = \"on\"\n"), "{text}");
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
    fn bad_entries_are_errors_that_name_the_parameter_or_the_line() {
        let mut v = Values::new(table()).unwrap();
        let e = apply(&mut v, "# ok\nk = -1\n").unwrap_err();
        assert!(e.contains("k: ") && e.contains("outside"), "{e}");
        let e = apply(&mut v, "y = 1\n").unwrap_err();
        assert!(e.contains("no parameter \"y\""), "{e}");
        let e = apply(&mut v, "mode = \"maybe\"\n").unwrap_err();
        assert!(e.contains("not a value of Integer"), "{e}");
        let e = apply(&mut v, "flag = 1\n").unwrap_err();
        assert!(e.contains("not a value of Boolean"), "{e}");
        let e = apply(&mut v, "k = 1.0\nmode = on\n").unwrap_err();
        assert!(e.contains(START_VALUES_FILE) && e.contains("line 2"), "{e}");
        assert!(with_starts(table(), &[("k".into(), Start::Boolean(true))]).is_err());
    }
}
