//! The variable table: one [`Variable`] per scalar variable, built with a small builder.
//!
//! The same table feeds the value storage ([`crate::Values`]), the validation done by the glue
//! and the generated `modelDescription.xml`, so the three cannot disagree.

/// The base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `fmi2Real` (`f64`).
    Real,
    /// `fmi2Integer` (`i32`).
    Integer,
    /// `fmi2Boolean` (`bool`).
    Boolean,
    /// `fmi2String`.
    String,
}

impl VarType {
    /// The XML element name (`"Real"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// `causality` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Set by the master before or during initialization (or while stepping when tunable).
    Parameter,
    /// Computed by the model from parameters during initialization.
    CalculatedParameter,
    /// Set by the master before each step.
    Input,
    /// Computed by the model, read by the master.
    Output,
    /// Internal, readable only.
    Local,
}

impl Causality {
    /// The XML attribute value.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// `variability` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// Changes only at event instants, the master may set it between steps (parameters).
    Tunable,
    /// Changes only at communication points.
    Discrete,
    /// May change continuously (Real only).
    Continuous,
}

impl Variability {
    /// The XML attribute value.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// `initial` of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    /// The start value is the initial value.
    Exact,
    /// The start value is a guess the model may change during initialization.
    Approx,
    /// The model computes the initial value; no start value.
    Calculated,
}

impl Initial {
    /// The XML attribute value.
    pub fn name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// A typed start value.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// Real start.
    Real(f64),
    /// Integer start.
    Integer(i32),
    /// Boolean start.
    Boolean(bool),
    /// String start.
    String(String),
}

/// A Rust type that holds the values of one FMI base type: a parameter's field type.
pub trait StartValue: Sized {
    /// The base type.
    const TYPE: VarType;
    /// The value of a start of this base type; `None` for another base type.
    fn from_start(s: &Start) -> Option<Self>;
    /// As a start.
    fn into_start(self) -> Start;
}

macro_rules! start_value {
    ($($t:ty => $variant:ident),*) => {$(
        impl StartValue for $t {
            const TYPE: VarType = VarType::$variant;
            fn from_start(s: &Start) -> Option<Self> {
                match s {
                    Start::$variant(x) => Some(x.clone()),
                    _ => None,
                }
            }
            fn into_start(self) -> Start {
                Start::$variant(self)
            }
        }
    )*};
}

start_value!(f64 => Real, i32 => Integer, bool => Boolean, String => String);

impl Start {
    /// The base type this start value belongs to.
    pub fn var_type(&self) -> VarType {
        match self {
            Start::Real(_) => VarType::Real,
            Start::Integer(_) => VarType::Integer,
            Start::Boolean(_) => VarType::Boolean,
            Start::String(_) => VarType::String,
        }
    }
}

/// An Enumeration type: its name in `<TypeDefinitions>` and its items, valued 1, 2, ... in
/// order. The variable is an Integer to the C API (`fmi2GetInteger`/`fmi2SetInteger`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnumType {
    /// The `SimpleType` name, e.g. `"Scheme"`.
    pub name: String,
    /// The item names; item `k` (0-based) has the value `k + 1`.
    pub items: Vec<String>,
}

impl EnumType {
    /// The value of the item called `name`.
    pub fn value_of(&self, name: &str) -> Option<i32> {
        let k = self.items.iter().position(|i| i == name)?;
        i32::try_from(k + 1).ok()
    }

    /// The name of the item with value `value`.
    pub fn item(&self, value: i32) -> Option<&str> {
        let k = usize::try_from(value).ok()?.checked_sub(1)?;
        self.items.get(k).map(String::as_str)
    }
}

/// One scalar variable. Build it with [`Variable::real`], [`Variable::integer`], ... and the
/// chained setters.
///
/// ```
/// use fmi2::{Causality, Variable};
/// let v = Variable::real("gain", 3).parameter().start(2.0).unit("1").min(0.0).max(10.0);
/// assert_eq!(v.causality, Causality::Parameter);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Unique name.
    pub name: String,
    /// Value reference, unique per base type.
    pub vr: u32,
    /// Base type.
    pub var_type: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// `initial`, `None` where the standard forbids it (inputs).
    pub initial: Option<Initial>,
    /// Start value (`None` only for `initial = calculated`).
    pub start: Option<Start>,
    /// Unit name (Real only), declared in `UnitDefinitions`.
    pub unit: Option<String>,
    /// Human description.
    pub description: Option<String>,
    /// Lower bound (Real and Integer), checked by the glue on every set.
    pub min: Option<f64>,
    /// Upper bound (Real and Integer), checked by the glue on every set.
    pub max: Option<f64>,
    /// The Enumeration type of an Enumeration variable (stored and set as an Integer).
    pub enumeration: Option<EnumType>,
}

impl Variable {
    fn new(name: &str, vr: u32, var_type: VarType, start: Start) -> Variable {
        Variable {
            name: name.to_owned(),
            vr,
            var_type,
            causality: Causality::Local,
            variability: if var_type == VarType::Real {
                Variability::Continuous
            } else {
                Variability::Discrete
            },
            initial: Some(Initial::Exact),
            start: Some(start),
            unit: None,
            description: None,
            min: None,
            max: None,
            enumeration: None,
        }
    }

    /// A Real local variable with start 0.
    pub fn real(name: &str, vr: u32) -> Variable {
        Variable::new(name, vr, VarType::Real, Start::Real(0.0))
    }

    /// An Integer local variable with start 0.
    pub fn integer(name: &str, vr: u32) -> Variable {
        Variable::new(name, vr, VarType::Integer, Start::Integer(0))
    }

    /// A Boolean local variable with start false.
    pub fn boolean(name: &str, vr: u32) -> Variable {
        Variable::new(name, vr, VarType::Boolean, Start::Boolean(false))
    }

    /// An Enumeration local variable of type `type_name` with these items, start the first.
    /// The glue accepts the values 1 to `items.len()` only.
    ///
    /// ```
    /// let v = fmi2::Variable::enumeration("mode", 0, "Mode", &["off", "on"]).parameter().start_item("on");
    /// assert_eq!(v.start, Some(fmi2::Start::Integer(2)));
    /// ```
    pub fn enumeration(name: &str, vr: u32, type_name: &str, items: &[&str]) -> Variable {
        let mut v = Variable::new(name, vr, VarType::Integer, Start::Integer(1));
        v.min = Some(1.0);
        v.max = Some(items.len() as f64);
        v.enumeration = Some(EnumType {
            name: type_name.to_owned(),
            items: items.iter().map(|i| (*i).to_owned()).collect(),
        });
        v
    }

    /// Sets the start value of an Enumeration variable by item name (an unknown name leaves
    /// start 0, which the table check reports).
    pub fn start_item(mut self, item: &str) -> Variable {
        let value = self.enumeration.as_ref().and_then(|e| e.value_of(item));
        self.start = Some(Start::Integer(value.unwrap_or(0)));
        self
    }

    /// A String local variable with start "".
    pub fn string(name: &str, vr: u32) -> Variable {
        Variable::new(name, vr, VarType::String, Start::String(String::new()))
    }

    /// Makes it a fixed parameter (`initial = exact`).
    pub fn parameter(mut self) -> Variable {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self
    }

    /// Makes it a tunable parameter: the master may also set it between steps.
    pub fn tunable(mut self) -> Variable {
        self = self.parameter();
        self.variability = Variability::Tunable;
        self
    }

    /// Makes it an input (discrete unless Real; no `initial`).
    pub fn input(mut self) -> Variable {
        self.causality = Causality::Input;
        self.initial = None;
        self
    }

    /// Makes it an output computed at initialization (`initial = calculated`, no start).
    pub fn output(mut self) -> Variable {
        self.causality = Causality::Output;
        self.initial = Some(Initial::Calculated);
        self.start = None;
        self
    }

    /// Makes it an output whose start value is its initial value (`initial = exact`).
    pub fn output_exact(mut self) -> Variable {
        self.causality = Causality::Output;
        self.initial = Some(Initial::Exact);
        self
    }

    /// Sets the variability explicitly (e.g. `Discrete` for a Real sampled output).
    pub fn variability(mut self, variability: Variability) -> Variable {
        self.variability = variability;
        self
    }

    /// Sets the start value (converted to the variable's base type where it can be).
    pub fn start(mut self, start: impl Into<Start>) -> Variable {
        let start = start.into();
        self.start = Some(match (self.var_type, start) {
            (VarType::Real, Start::Integer(i)) => Start::Real(f64::from(i)),
            (_, s) => s,
        });
        self
    }

    /// Sets the unit (Real only).
    pub fn unit(mut self, unit: &str) -> Variable {
        self.unit = Some(unit.to_owned());
        self
    }

    /// Sets the description.
    pub fn description(mut self, description: &str) -> Variable {
        self.description = Some(description.to_owned());
        self
    }

    /// Sets the lower bound.
    pub fn min(mut self, min: f64) -> Variable {
        self.min = Some(min);
        self
    }

    /// Sets the upper bound.
    pub fn max(mut self, max: f64) -> Variable {
        self.max = Some(max);
        self
    }

    /// Whether the master may set it in the given phase of the instance.
    pub(crate) fn settable(&self, initialized: bool) -> bool {
        match self.causality {
            Causality::Input => true,
            Causality::Parameter => {
                !initialized && self.variability != Variability::Constant
                    || self.variability == Variability::Tunable
            }
            _ => false,
        }
    }
}

impl From<f64> for Start {
    fn from(v: f64) -> Start {
        Start::Real(v)
    }
}
impl From<i32> for Start {
    fn from(v: i32) -> Start {
        Start::Integer(v)
    }
}
impl From<bool> for Start {
    fn from(v: bool) -> Start {
        Start::Boolean(v)
    }
}
impl From<&str> for Start {
    fn from(v: &str) -> Start {
        Start::String(v.to_owned())
    }
}

/// Checks a table for the mistakes the standard forbids: duplicate names, duplicate value
/// references per type, start values of the wrong type, illegal causality/variability pairs.
pub(crate) fn check_table(vars: &[Variable]) -> Result<(), String> {
    let mut names = std::collections::HashSet::new();
    let mut refs = std::collections::HashSet::new();
    for v in vars {
        if !names.insert(v.name.as_str()) {
            return Err(format!("variable name \"{}\" is not unique", v.name));
        }
        if !refs.insert((v.var_type, v.vr)) {
            return Err(format!(
                "value reference {} of {} variable \"{}\" is not unique",
                v.vr,
                v.var_type.name(),
                v.name
            ));
        }
        if let Some(s) = &v.start {
            if s.var_type() != v.var_type {
                return Err(format!(
                    "variable \"{}\" (vr {}) is {} but its start value is {}",
                    v.name,
                    v.vr,
                    v.var_type.name(),
                    s.var_type().name()
                ));
            }
        }
        let legal = match v.causality {
            Causality::Parameter | Causality::CalculatedParameter => {
                matches!(v.variability, Variability::Fixed | Variability::Tunable)
            }
            Causality::Input => {
                matches!(
                    v.variability,
                    Variability::Discrete | Variability::Continuous
                )
            }
            Causality::Output => {
                v.variability != Variability::Fixed && v.variability != Variability::Tunable
            }
            Causality::Local => true,
        };
        if !legal || (v.variability == Variability::Continuous && v.var_type != VarType::Real) {
            return Err(format!(
                "variable \"{}\" (vr {}): causality {} with variability {} is not allowed",
                v.name,
                v.vr,
                v.causality.name(),
                v.variability.name()
            ));
        }
        if let Some(e) = &v.enumeration {
            let start_ok = match &v.start {
                Some(Start::Integer(i)) => e.item(*i).is_some(),
                _ => v.start.is_none(),
            };
            if v.var_type != VarType::Integer || e.items.is_empty() || !start_ok {
                return Err(format!(
                    "enumeration variable \"{}\" (vr {}) needs items and a start value that is \
                     one of them",
                    v.name, v.vr
                ));
            }
            let clash = vars
                .iter()
                .filter_map(|w| w.enumeration.as_ref())
                .any(|f| f.name == e.name && f.items != e.items);
            if clash {
                return Err(format!(
                    "enumeration type \"{}\" is declared with different items",
                    e.name
                ));
            }
        }
        let needs_start = v.causality == Causality::Input
            || matches!(v.initial, Some(Initial::Exact | Initial::Approx));
        if needs_start != v.start.is_some() {
            return Err(format!(
                "variable \"{}\" (vr {}) {} a start value",
                v.name,
                v.vr,
                if needs_start {
                    "needs"
                } else {
                    "must not have"
                }
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builder_sets_the_fmi_defaults() {
        let u = Variable::real("u", 1).input();
        assert_eq!(u.initial, None);
        assert_eq!(u.variability, Variability::Continuous);
        let y = Variable::integer("n", 2).output();
        assert_eq!(y.initial, Some(Initial::Calculated));
        assert_eq!(y.start, None);
        let k = Variable::real("k", 3).parameter().start(2);
        assert_eq!(k.start, Some(Start::Real(2.0)));
        assert!(k.settable(false) && !k.settable(true));
        assert!(Variable::real("t", 4).tunable().settable(true));
        assert!(!y.settable(false));
    }

    #[test]
    fn check_table_rejects_duplicates_and_bad_starts() {
        let ok = vec![
            Variable::real("a", 0).input(),
            Variable::integer("b", 0).output(),
        ];
        assert!(check_table(&ok).is_ok());
        let dup = vec![Variable::real("a", 0), Variable::real("b", 0)];
        assert!(check_table(&dup).unwrap_err().contains("value reference 0"));
        let name = vec![Variable::real("a", 0), Variable::integer("a", 1)];
        assert!(check_table(&name).unwrap_err().contains("not unique"));
        let wrong = vec![Variable::integer("a", 0).start(1.5)];
        assert!(check_table(&wrong)
            .unwrap_err()
            .contains("start value is Real"));
        let cont = vec![Variable::integer("a", 0).variability(Variability::Continuous)];
        assert!(check_table(&cont).is_err());
        let unknown = vec![Variable::enumeration("m", 0, "M", &["a"]).start_item("b")];
        assert!(check_table(&unknown).unwrap_err().contains("one of them"));
        let clash = vec![
            Variable::enumeration("m", 0, "M", &["a"]),
            Variable::enumeration("n", 1, "M", &["a", "b"]),
        ];
        assert!(check_table(&clash).unwrap_err().contains("different items"));
    }
}
