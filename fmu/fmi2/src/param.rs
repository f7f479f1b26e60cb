//! A model's declarative table: one [`Row`] per variable, the [`Variable`] and, for a
//! parameter, the field of the model's configuration `C` it sets and reads.
//!
//! `modelDescription.xml` (through [`Table::variables`]), the dispatch of the master's sets
//! ([`Table::apply`]), the start values (read from a default configuration) and the parameter
//! tables of the docs ([`markdown`]) all come from the one list, so they cannot drift apart.

use crate::values::Values;
use crate::variable::{Start, StartValue, Variability, Variable};
use crate::RealRef;

type Set<C> = Box<dyn Fn(&mut C, &Start) -> Result<(), String> + Send + Sync>;
type Get<C> = Box<dyn Fn(&C) -> Option<Start> + Send + Sync>;

/// One variable and, for a parameter, how it reaches the configuration `C`.
pub struct Row<C> {
    /// The variable as `modelDescription.xml` declares it.
    pub var: Variable,
    set: Option<Set<C>>,
    get: Option<Get<C>>,
}

impl<C> Row<C> {
    /// A variable the model reads or writes itself: inputs, outputs, and the parameters that
    /// choose the configuration (a preset) rather than set one of its fields.
    pub fn plain(var: Variable) -> Row<C> {
        Row {
            var,
            set: None,
            get: None,
        }
    }

    /// A Real input the model reads itself at each step (discrete, as a co-simulation input
    /// is between communication points).
    pub fn real_input(name: &str, h: RealRef, unit: &str, description: &str) -> Row<C> {
        Row::signal(Variable::real(name, h.0).input(), unit, description)
    }

    /// A Real output the model writes itself at each step.
    pub fn real_output(name: &str, h: RealRef, unit: &str, description: &str) -> Row<C> {
        Row::signal(Variable::real(name, h.0).output(), unit, description)
    }

    /// A signal between steps: discrete, with its unit and description.
    fn signal(var: Variable, unit: &str, description: &str) -> Row<C> {
        Row::plain(
            var.variability(Variability::Discrete)
                .unit(unit)
                .description(description),
        )
    }

    /// A parameter over a field of `C` of the variable's base type (`f64` for a Real, `i32`,
    /// `bool` for a switch the master turns either way, `String`); `get` is `None` where the
    /// field does not exist (a kicking field of a dribbling configuration).
    pub fn value<T: StartValue + 'static>(
        var: Variable,
        get: impl Fn(&C) -> Option<T> + Send + Sync + 'static,
        set: impl Fn(&mut C, T) -> Result<(), String> + Send + Sync + 'static,
    ) -> Row<C> {
        assert_eq!(var.var_type, T::TYPE, "{}: field of another type", var.name);
        let name = var.name.clone();
        Row {
            var,
            set: Some(Box::new(move |c, s| match T::from_start(s) {
                Some(x) => set(c, x),
                None => Err(format!("{name}: {s:?} is of the wrong type")),
            })),
            get: Some(Box::new(move |c| get(c).map(T::into_start))),
        }
    }

    /// An Enumeration parameter of type `type_name` over a field of `C` whose Rust enum has
    /// the values `items`, each with its one public name (item `k` is value `k + 1`).
    pub fn choice<T: Copy + PartialEq + Send + Sync + 'static>(
        name: &str,
        vr: u32,
        type_name: &str,
        items: Vec<(String, T)>,
        get: impl Fn(&C) -> Option<T> + Send + Sync + 'static,
        set: impl Fn(&mut C, T) -> Result<(), String> + Send + Sync + 'static,
    ) -> Row<C> {
        let names: Vec<&str> = items.iter().map(|(n, _)| n.as_str()).collect();
        let var = Variable::enumeration(name, vr, type_name, &names).parameter();
        let values: Vec<T> = items.iter().map(|(_, t)| *t).collect();
        let back = values.clone();
        let label = name.to_owned();
        Row {
            var,
            set: Some(Box::new(move |c, s| {
                let item = match s {
                    Start::Integer(k) => usize::try_from(k.saturating_sub(1))
                        .ok()
                        .filter(|_| *k >= 1)
                        .and_then(|k| values.get(k)),
                    _ => None,
                };
                match item {
                    Some(t) => set(c, *t),
                    None => Err(format!("{label}: {s:?} is not one of its items")),
                }
            })),
            get: Some(Box::new(move |c| {
                let t = get(c)?;
                let k = back.iter().position(|x| *x == t)?;
                Some(Start::Integer(i32::try_from(k + 1).ok()?))
            })),
        }
    }

    /// The row with its variable changed by `f` (a description, bounds, a unit).
    pub fn with(mut self, f: impl FnOnce(Variable) -> Variable) -> Row<C> {
        self.var = f(self.var);
        self
    }

    /// Whether the row sets a field of the configuration.
    pub fn sets_config(&self) -> bool {
        self.set.is_some()
    }

    /// The configuration's value of this parameter: what it runs with when the master sets
    /// nothing (`None` for a plain row, or a field `c` does not have).
    pub fn get(&self, c: &C) -> Option<Start> {
        self.get.as_ref().and_then(|g| g(c))
    }

    /// Writes `value` into `c` (a plain row ignores it).
    pub fn set(&self, c: &mut C, value: &Start) -> Result<(), String> {
        match &self.set {
            Some(s) => s(c, value).map_err(|e| format!("parameter {}: {e}", self.var.name)),
            None => Ok(()),
        }
    }
}

/// A model's table: its rows in `modelDescription.xml` order.
pub struct Table<C> {
    rows: Vec<Row<C>>,
}

impl<C> Table<C> {
    /// The table of `rows`; each parameter's start value is read from `default`, the
    /// configuration the model runs with when the master sets nothing.
    pub fn new(mut rows: Vec<Row<C>>, default: &C) -> Table<C> {
        for r in &mut rows {
            if let Some(start) = r.get(default) {
                r.var.start = Some(start);
            }
        }
        Table { rows }
    }

    /// The rows.
    pub fn rows(&self) -> &[Row<C>] {
        &self.rows
    }

    /// The row of the variable `name`.
    pub fn row(&self, name: &str) -> Option<&Row<C>> {
        self.rows.iter().find(|r| r.var.name == name)
    }

    /// The variables, for [`crate::Model::variables`].
    pub fn variables(&self) -> Vec<Variable> {
        self.rows.iter().map(|r| r.var.clone()).collect()
    }

    /// Sets in `config` every parameter the master set, in table order; what it did not set
    /// keeps the configuration's value.
    pub fn apply(&self, values: &Values, config: &mut C) -> Result<(), String> {
        for r in self.rows.iter().filter(|r| r.sets_config()) {
            if let Some(value) = values.given(&r.var) {
                r.set(config, &value)?;
            }
        }
        Ok(())
    }
}

fn show(var: &Variable, start: &Start) -> String {
    match (start, &var.enumeration) {
        (Start::Integer(i), Some(e)) => format!("`{}`", e.item(*i).unwrap_or("?")),
        (Start::Real(x), _) => format!("{x}"),
        (Start::Integer(i), None) => i.to_string(),
        (Start::Boolean(b), _) => b.to_string(),
        (Start::String(s), _) if s.is_empty() => "\"\"".into(),
        (Start::String(s), _) => format!("`{s}`"),
    }
}

/// The variables of `vars` as a Markdown table (name, value reference, type, causality, unit,
/// start, range or Enumeration items, description), for the READMEs.
pub fn markdown(vars: &[Variable]) -> String {
    let mut out = String::from(
        "| name | vr | type | causality | unit | start | range or items | description |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for v in vars {
        let ty = match &v.enumeration {
            Some(e) => format!("Enumeration `{}`", e.name),
            None => v.var_type.name().to_owned(),
        };
        let range = match (&v.enumeration, v.min, v.max) {
            (Some(e), _, _) => e.items.join(", "),
            (None, None, None) => String::new(),
            (None, lo, hi) => format!(
                "[{}, {}]",
                lo.map_or("-inf".into(), |x| format!("{x:e}").replace("e0", "")),
                hi.map_or("inf".into(), |x| format!("{x}"))
            ),
        };
        let start = v.start.as_ref().map(|s| show(v, s)).unwrap_or_default();
        let unit = v.unit.clone().unwrap_or_default();
        let description = v
            .description
            .clone()
            .unwrap_or_default()
            .replace('|', "\\|");
        out.push_str(&format!(
            "| `{}` | {} | {ty} | {} | {unit} | {start} | {range} | {description} |\n",
            v.name,
            v.vr,
            v.causality.name()
        ));
    }
    out
}

/// Checks that the part of the Markdown file `path` between the markers `marker` is `table`;
/// the error shows the lines that differ and `regenerate`, the command that rewrites it.
pub fn check_between_markers(
    path: &std::path::Path,
    marker: &str,
    table: &str,
    regenerate: &str,
) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let old = between_markers(&text, marker).ok_or_else(|| {
        format!(
            "{}: no <!-- begin {marker} --> ... end markers",
            path.display()
        )
    })?;
    if old == table {
        return Ok(());
    }
    let (o, n): (Vec<&str>, Vec<&str>) = (old.lines().collect(), table.lines().collect());
    let mut diff = String::new();
    for k in 0..o.len().max(n.len()) {
        let (a, b) = (o.get(k), n.get(k));
        if a != b {
            diff.push_str(&format!(
                "line {}:\n- {}\n+ {}\n",
                k + 1,
                a.unwrap_or(&""),
                b.unwrap_or(&"")
            ));
        }
    }
    Err(format!(
        "{} is not the variable table (- README, + table):\n{diff}regenerate it with `{regenerate}`",
        path.display()
    ))
}

/// The two README tests of an FMU crate: its `README.md`'s table between the `variables`
/// markers is `$model`'s variables rendered by [`markdown`], and an ignored test, run by name,
/// rewrites it. `$package` names the crate in the regenerate command the failure prints.
#[macro_export]
macro_rules! readme_table_tests {
    ($model:ty, $package:literal) => {
        const README: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");

        /// The README's variable table is the table rendered.
        #[test]
        fn readme_table_is_the_table() {
            let table = $crate::markdown(&<$model as $crate::Model>::variables());
            let regenerate = concat!(
                "cargo test --release -p ",
                $package,
                " -- --ignored regenerate_readme_table"
            );
            if let Err(e) =
                $crate::check_between_markers(README.as_ref(), "variables", &table, regenerate)
            {
                panic!("{e}");
            }
        }

        /// Rewrites the README's variable table (run by name).
        #[test]
        #[ignore = "rewrites README.md; run it by name after changing the table"]
        fn regenerate_readme_table() {
            let table = $crate::markdown(&<$model as $crate::Model>::variables());
            $crate::write_between_markers(README.as_ref(), "variables", &table).unwrap();
        }
    };
}

/// Rewrites the part of the Markdown file `path` between the markers `marker` as `table`.
pub fn write_between_markers(
    path: &std::path::Path,
    marker: &str,
    table: &str,
) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let new = replace_between_markers(&text, marker, table).ok_or_else(|| {
        format!(
            "{}: no <!-- begin {marker} --> ... end markers",
            path.display()
        )
    })?;
    std::fs::write(path, new).map_err(|e| format!("{}: {e}", path.display()))
}

/// The text between the lines `<!-- begin {marker} -->` and `<!-- end {marker} -->` of
/// `text`, or `None` when the markers are missing.
pub fn between_markers<'a>(text: &'a str, marker: &str) -> Option<&'a str> {
    let begin = format!("<!-- begin {marker} -->\n");
    let end = format!("<!-- end {marker} -->");
    let from = text.find(&begin)? + begin.len();
    let to = from + text[from..].find(&end)?;
    Some(&text[from..to])
}

/// `text` with the part between the markers replaced by `table`.
pub fn replace_between_markers(text: &str, marker: &str, table: &str) -> Option<String> {
    let old = between_markers(text, marker)?;
    let from = old.as_ptr() as usize - text.as_ptr() as usize;
    Some(format!(
        "{}{table}{}",
        &text[..from],
        &text[from + old.len()..]
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Default, Clone, Copy, PartialEq)]
    enum Mode {
        #[default]
        Off,
        On,
    }

    #[derive(Default)]
    struct Config {
        gain: f64,
        mode: Mode,
    }

    fn table() -> Table<Config> {
        Table::new(
            vec![
                Row::value(
                    Variable::real("gain", 0).parameter(),
                    |c: &Config| Some(c.gain),
                    |c, x| {
                        c.gain = x;
                        Ok(())
                    },
                ),
                Row::choice(
                    "mode",
                    1,
                    "Mode",
                    vec![("off".into(), Mode::Off), ("on".into(), Mode::On)],
                    |c: &Config| Some(c.mode),
                    |c, m| {
                        c.mode = m;
                        Ok(())
                    },
                ),
            ],
            &Config {
                gain: 2.5,
                mode: Mode::On,
            },
        )
    }

    #[test]
    fn starts_come_from_the_default_and_only_given_values_apply() {
        let t = table();
        let vars = t.variables();
        assert_eq!(vars[0].start, Some(Start::Real(2.5)));
        assert_eq!(vars[1].start, Some(Start::Integer(2)));
        let mut values = Values::new(vars).unwrap();
        let mut c = Config::default();
        t.apply(&values, &mut c).unwrap();
        assert_eq!(
            (c.gain, c.mode),
            (0.0, Mode::Off),
            "nothing given, nothing set"
        );
        values.set_integers_checked(&[1], &[1], false).unwrap();
        t.apply(&values, &mut c).unwrap();
        assert_eq!((c.gain, c.mode), (0.0, Mode::Off));
        let mut c = Config {
            gain: 1.0,
            mode: Mode::On,
        };
        t.apply(&values, &mut c).unwrap();
        assert_eq!((c.gain, c.mode), (1.0, Mode::Off), "a switch turned off");
    }

    #[test]
    fn markdown_lists_the_parameters_and_markers_replace() {
        let md = markdown(&table().variables());
        assert!(
            md.contains("| `mode` | 1 | Enumeration `Mode` | parameter |  | `on` | off, on |"),
            "{md}"
        );
        let doc = "a\n<!-- begin t -->\nold\n<!-- end t -->\nb\n";
        assert_eq!(between_markers(doc, "t"), Some("old\n"));
        let new = replace_between_markers(doc, "t", "new\n").unwrap();
        assert_eq!(new, "a\n<!-- begin t -->\nnew\n<!-- end t -->\nb\n");
    }
}
