//! [`Values`]: the typed storage of every variable, owned by the glue and lent to the model.
//!
//! Lookup by value reference is a dense table per base type (O(1), no allocation), so a get or
//! set on the happy path costs a few loads. The checked setters used by the glue validate every
//! element (causality, finiteness, min/max, NUL bytes) before they store any.

use std::ffi::{CStr, CString};
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use shortest::Shortest;

use crate::variable::{check_table, Start, VarType, Variable};

/// Value references above this are refused (the per-type lookup tables are dense).
pub const MAX_VALUE_REFERENCE: u32 = 1 << 20;
const NONE: u32 = u32::MAX;

/// Handle of a Real variable: its value reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RealRef(pub u32);
/// Handle of an Integer variable: its value reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct IntegerRef(pub u32);
/// Handle of a Boolean variable: its value reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BooleanRef(pub u32);
/// Handle of a String variable: its value reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StringRef(pub u32);

/// The variable table with its per-type lookup (shared by all copies of a [`Values`]).
#[derive(Debug)]
pub(crate) struct Table {
    pub(crate) vars: Vec<Variable>,
    /// Per type: value reference -> slot.
    slot: [Vec<u32>; 4],
    /// Per type: slot -> index into `vars`.
    var_of: [Vec<u32>; 4],
}

fn type_index(t: VarType) -> usize {
    match t {
        VarType::Real => 0,
        VarType::Integer => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

impl Table {
    pub(crate) fn new(vars: Vec<Variable>) -> Result<Table, String> {
        check_table(&vars)?;
        let mut slot: [Vec<u32>; 4] = Default::default();
        let mut var_of: [Vec<u32>; 4] = Default::default();
        for (i, v) in vars.iter().enumerate() {
            if v.vr >= MAX_VALUE_REFERENCE {
                return Err(format!(
                    "value reference {} of \"{}\" is above the supported {MAX_VALUE_REFERENCE}",
                    v.vr, v.name
                ));
            }
            let t = type_index(v.var_type);
            let vr = v.vr as usize;
            if slot[t].len() <= vr {
                slot[t].resize(vr + 1, NONE);
            }
            slot[t][vr] = var_of[t].len() as u32;
            var_of[t].push(i as u32);
        }
        Ok(Table { vars, slot, var_of })
    }

    #[inline]
    fn slot(&self, t: VarType, vr: u32) -> Option<usize> {
        match self.slot[type_index(t)].get(vr as usize) {
            Some(&s) if s != NONE => Some(s as usize),
            _ => None,
        }
    }
}

/// Typed storage for every variable of a model, indexed by value reference.
#[derive(Debug, Clone)]
pub struct Values {
    table: Arc<Table>,
    reals: Vec<f64>,
    integers: Vec<i32>,
    booleans: Vec<bool>,
    strings: Vec<CString>,
    /// Per variable (table order): the master set it (fmi2Set*, or the FMU's start-values
    /// file), so a model can tell a value it was given from a start value.
    given: Vec<bool>,
}

impl Values {
    /// Storage for a table, every variable at its start value (0, false or "" without one).
    pub fn new(vars: Vec<Variable>) -> Result<Values, String> {
        let table = Arc::new(Table::new(vars)?);
        let mut values = Values {
            reals: vec![0.0; table.var_of[0].len()],
            integers: vec![0; table.var_of[1].len()],
            booleans: vec![false; table.var_of[2].len()],
            strings: vec![CString::default(); table.var_of[3].len()],
            given: vec![false; table.vars.len()],
            table,
        };
        values.reset()?;
        Ok(values)
    }

    /// Puts every variable back to its start value.
    pub(crate) fn reset(&mut self) -> Result<(), String> {
        let table = Arc::clone(&self.table);
        self.given.fill(false);
        for v in &table.vars {
            let s = table.slot(v.var_type, v.vr).unwrap_or(0);
            match &v.start {
                Some(Start::Real(x)) => self.reals[s] = *x,
                Some(Start::Integer(x)) => self.integers[s] = *x,
                Some(Start::Boolean(x)) => self.booleans[s] = *x,
                Some(Start::String(x)) => {
                    self.strings[s] = CString::new(x.as_str())
                        .map_err(|_| format!("start value of \"{}\" contains a NUL byte", v.name))?
                }
                None => match v.var_type {
                    VarType::Real => self.reals[s] = 0.0,
                    VarType::Integer => self.integers[s] = 0,
                    VarType::Boolean => self.booleans[s] = false,
                    VarType::String => self.strings[s] = CString::default(),
                },
            }
        }
        Ok(())
    }

    /// The variable table.
    pub fn variables(&self) -> &[Variable] {
        &self.table.vars
    }

    fn index(&self, t: VarType, vr: u32) -> Option<usize> {
        let s = self.table.slot(t, vr)?;
        Some(self.table.var_of[type_index(t)][s] as usize)
    }

    fn mark_given(&mut self, t: VarType, vr: u32) {
        if let Some(i) = self.index(t, vr) {
            self.given[i] = true;
        }
    }

    /// Sets the variable `name` before initialization as a master would: checked like
    /// `fmi2Set*`, and given from then on (for tests and in-process masters).
    pub fn set_by_name(&mut self, name: &str, value: Start) -> Result<(), String> {
        let var = self
            .variables()
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| format!("no variable \"{name}\""))?;
        let vr = var.vr;
        match (var.var_type, value) {
            (VarType::Real, Start::Real(x)) => self.set_reals_checked(&[vr], &[x], false).map(drop),
            (VarType::Integer, Start::Integer(x)) => self.set_integers_checked(&[vr], &[x], false),
            (VarType::Boolean, Start::Boolean(x)) => self.set_booleans_checked(&[vr], |_| x, false),
            (VarType::String, Start::String(x)) => {
                let c = CString::new(x).map_err(|_| format!("{name}: a NUL byte"))?;
                self.set_strings_checked(&[vr], &[c.as_c_str()], false)
            }
            (t, v) => Err(format!("{name} is {}, not {v:?}", t.name())),
        }
    }

    /// The value of `var` if the master set it (`None`: it holds its start value, or the
    /// model's), typed; an Enumeration's value is its Integer.
    pub fn given(&self, var: &Variable) -> Option<Start> {
        let i = self.index(var.var_type, var.vr)?;
        if !self.given[i] {
            return None;
        }
        Some(match var.var_type {
            VarType::Real => Start::Real(self.real(RealRef(var.vr))),
            VarType::Integer => Start::Integer(self.integer(IntegerRef(var.vr))),
            VarType::Boolean => Start::Boolean(self.boolean(BooleanRef(var.vr))),
            VarType::String => Start::String(self.string(StringRef(var.vr)).to_owned()),
        })
    }

    /// A Real value (NaN for a handle that is not in the table).
    #[inline]
    pub fn real(&self, h: RealRef) -> f64 {
        self.table
            .slot(VarType::Real, h.0)
            .map_or(f64::NAN, |s| self.reals[s])
    }
    /// An Integer value (0 for a handle that is not in the table).
    #[inline]
    pub fn integer(&self, h: IntegerRef) -> i32 {
        self.table
            .slot(VarType::Integer, h.0)
            .map_or(0, |s| self.integers[s])
    }
    /// A Boolean value (false for a handle that is not in the table).
    #[inline]
    pub fn boolean(&self, h: BooleanRef) -> bool {
        self.table
            .slot(VarType::Boolean, h.0)
            .is_some_and(|s| self.booleans[s])
    }
    /// The item name of an Enumeration variable's value ("" for a handle that is not an
    /// Enumeration in the table, or a value that is not one of its items).
    pub fn item(&self, h: IntegerRef) -> &str {
        let Some(s) = self.table.slot(VarType::Integer, h.0) else {
            return "";
        };
        let var = &self.table.vars[self.table.var_of[1][s] as usize];
        var.enumeration
            .as_ref()
            .and_then(|e| e.item(self.integers[s]))
            .unwrap_or("")
    }

    /// A String value ("" for a handle that is not in the table).
    pub fn string(&self, h: StringRef) -> &str {
        self.table
            .slot(VarType::String, h.0)
            .and_then(|s| self.strings[s].to_str().ok())
            .unwrap_or("")
    }

    /// Sets a Real (the model side: no causality check; a handle not in the table writes nothing).
    #[inline]
    pub fn set_real(&mut self, h: RealRef, v: f64) {
        if let Some(s) = self.table.slot(VarType::Real, h.0) {
            self.reals[s] = v;
        }
    }
    /// Sets an Integer (model side).
    #[inline]
    pub fn set_integer(&mut self, h: IntegerRef, v: i32) {
        if let Some(s) = self.table.slot(VarType::Integer, h.0) {
            self.integers[s] = v;
        }
    }
    /// Sets a Boolean (model side).
    #[inline]
    pub fn set_boolean(&mut self, h: BooleanRef, v: bool) {
        if let Some(s) = self.table.slot(VarType::Boolean, h.0) {
            self.booleans[s] = v;
        }
    }
    /// Sets a String (model side); a string with a NUL byte is cut at it.
    pub fn set_string(&mut self, h: StringRef, v: &str) {
        if let Some(s) = self.table.slot(VarType::String, h.0) {
            let cut = v.split('\0').next().unwrap_or("");
            self.strings[s] = CString::new(cut).unwrap_or_default();
        }
    }

    /// The storage slot of `(t, vr)`, or the error that names an unknown value reference.
    #[inline]
    fn slot_of(&self, t: VarType, vr: u32) -> Result<usize, String> {
        self.table
            .slot(t, vr)
            .ok_or_else(|| format!("unknown value reference {vr} for a {} variable", t.name()))
    }

    /// Finds the variable, checks that the master may set it now.
    #[inline]
    fn check_settable(
        &self,
        t: VarType,
        vr: u32,
        initialized: bool,
    ) -> Result<(usize, &Variable), String> {
        let s = self.slot_of(t, vr)?;
        let v = &self.table.vars[self.table.var_of[type_index(t)][s] as usize];
        if !v.settable(initialized) {
            return Err(format!(
                "setting variable \"{}\" (vr {vr}, causality {}, variability {}) is not allowed{}",
                v.name,
                v.causality.name(),
                v.variability.name(),
                if initialized {
                    " after initialization"
                } else {
                    ""
                }
            ));
        }
        Ok((s, v))
    }

    fn check_range(v: &Variable, x: f64) -> Result<(), String> {
        if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
            return Err(format!(
                "value {} for variable \"{}\" (vr {}) is outside [{}, {}]",
                Shortest(x),
                v.name,
                v.vr,
                Shortest(v.min.unwrap_or(f64::NEG_INFINITY)),
                Shortest(v.max.unwrap_or(f64::INFINITY))
            ));
        }
        Ok(())
    }

    /// The glue's checked Real set: all elements are validated before any is stored.
    /// Checks and stores Real values. A non-finite value is an error for a parameter; for an
    /// input it is stored and reported back as a warning, so the model's own guard (the
    /// controller's rejection, the plant's action fault) sees it and nothing is lost.
    pub(crate) fn set_reals_checked(
        &mut self,
        vrs: &[u32],
        xs: &[f64],
        initialized: bool,
    ) -> Result<Option<String>, String> {
        let mut warning = None;
        for (&vr, &x) in vrs.iter().zip(xs) {
            let (_, v) = self.check_settable(VarType::Real, vr, initialized)?;
            if x.is_finite() {
                Self::check_range(v, x)?;
            } else if v.causality == crate::Causality::Input {
                warning.get_or_insert_with(|| {
                    format!(
                        "value {} for input \"{}\" (vr {vr}) is not finite; the model is \
                         stepped with it and handles it as a fault",
                        Shortest(x),
                        v.name
                    )
                });
            } else {
                return Err(format!(
                    "value {} for variable \"{}\" (vr {vr}) is not finite",
                    Shortest(x),
                    v.name
                ));
            }
        }
        for (&vr, &x) in vrs.iter().zip(xs) {
            self.set_real(RealRef(vr), x);
            self.mark_given(VarType::Real, vr);
        }
        Ok(warning)
    }

    pub(crate) fn set_integers_checked(
        &mut self,
        vrs: &[u32],
        xs: &[i32],
        initialized: bool,
    ) -> Result<(), String> {
        for (&vr, &x) in vrs.iter().zip(xs) {
            let (_, v) = self.check_settable(VarType::Integer, vr, initialized)?;
            Self::check_range(v, f64::from(x))?;
        }
        for (&vr, &x) in vrs.iter().zip(xs) {
            self.set_integer(IntegerRef(vr), x);
            self.mark_given(VarType::Integer, vr);
        }
        Ok(())
    }

    /// The glue's checked Boolean set.
    pub(crate) fn set_booleans_checked(
        &mut self,
        vrs: &[u32],
        xs: impl Fn(usize) -> bool,
        initialized: bool,
    ) -> Result<(), String> {
        for &vr in vrs {
            self.check_settable(VarType::Boolean, vr, initialized)?;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            self.set_boolean(BooleanRef(vr), xs(i));
            self.mark_given(VarType::Boolean, vr);
        }
        Ok(())
    }

    /// The glue's checked String set; strings arrive as C strings.
    pub(crate) fn set_strings_checked(
        &mut self,
        vrs: &[u32],
        xs: &[&CStr],
        initialized: bool,
    ) -> Result<(), String> {
        for (&vr, x) in vrs.iter().zip(xs) {
            let (_, v) = self.check_settable(VarType::String, vr, initialized)?;
            if x.to_str().is_err() {
                return Err(format!(
                    "value for variable \"{}\" (vr {vr}) is not UTF-8",
                    v.name
                ));
            }
        }
        for (&vr, x) in vrs.iter().zip(xs) {
            if let Some(s) = self.table.slot(VarType::String, vr) {
                self.strings[s] = (*x).to_owned();
            }
            self.mark_given(VarType::String, vr);
        }
        Ok(())
    }

    /// The glue's Real get: fails on the first unknown value reference.
    pub(crate) fn get_reals(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        for (&vr, o) in vrs.iter().zip(out) {
            *o = self.reals[self.slot_of(VarType::Real, vr)?];
        }
        Ok(())
    }
    /// The glue's Integer get.
    pub(crate) fn get_integers(&self, vrs: &[u32], out: &mut [i32]) -> Result<(), String> {
        for (&vr, o) in vrs.iter().zip(out) {
            *o = self.integers[self.slot_of(VarType::Integer, vr)?];
        }
        Ok(())
    }
    /// The glue's Boolean get.
    pub(crate) fn get_booleans(
        &self,
        vrs: &[u32],
        mut put: impl FnMut(usize, bool),
    ) -> Result<(), String> {
        for (i, &vr) in vrs.iter().enumerate() {
            put(i, self.booleans[self.slot_of(VarType::Boolean, vr)?]);
        }
        Ok(())
    }
    /// The glue's String get, as C strings owned by the storage.
    pub(crate) fn get_cstr(&self, vr: u32) -> Result<&CStr, String> {
        Ok(&self.strings[self.slot_of(VarType::String, vr)?])
    }

    /// The values alone, for a serialized FMU state.
    pub(crate) fn stored(&self) -> StoredValues {
        StoredValues {
            reals: self.reals.clone(),
            integers: self.integers.clone(),
            booleans: self.booleans.clone(),
            strings: self.strings.clone(),
            given: self.given.clone(),
        }
    }

    /// Takes back [`Values::stored`]; `Err` (and nothing changed) when they do not fit this
    /// table.
    pub(crate) fn restore_stored(&mut self, s: StoredValues) -> Result<(), String> {
        let want = [
            self.reals.len(),
            self.integers.len(),
            self.booleans.len(),
            self.strings.len(),
        ];
        let found = [
            s.reals.len(),
            s.integers.len(),
            s.booleans.len(),
            s.strings.len(),
        ];
        if found != want {
            return Err(format!(
                "{found:?} Real, Integer, Boolean and String values, this model has {want:?}"
            ));
        }
        if s.given.len() != self.given.len() {
            return Err("the stored values do not say which the master set".into());
        }
        self.reals = s.reals;
        self.integers = s.integers;
        self.booleans = s.booleans;
        self.strings = s.strings;
        self.given = s.given;
        Ok(())
    }
}

/// Every variable's value in value-reference order per type, without the table.
#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct StoredValues {
    reals: Vec<f64>,
    integers: Vec<i32>,
    booleans: Vec<bool>,
    strings: Vec<CString>,
    /// Which of them the master set (see [`Values::given`]).
    given: Vec<bool>,
}

#[cfg(test)]
#[path = "values_tests.rs"]
mod tests;
