//! The glue's `fmi2Set*` and `fmi2Get*`: the state check, then the checked access to the
//! [`Values`].

use std::ffi::CStr;

use super::Component;
use crate::ffi::Status;
use crate::model::Model;
use crate::state::Call;
use crate::values::Values;

impl<M: Model> Component<M> {
    /// Shared prologue of the setters: state check and the "initialized" flag.
    #[inline]
    pub(crate) fn set_with(
        &mut self,
        call: Call,
        f: impl FnOnce(&mut Values, bool) -> Result<(), String>,
    ) -> Status {
        if let Err(s) = self.check(call) {
            return s;
        }
        let initialized = self.phase.initialized();
        match f(&mut self.values, initialized) {
            Ok(()) => {
                // What the preview was built from has changed.
                self.preview = None;
                Status::Ok
            }
            Err(e) => self.fail(call, Status::Error, &e),
        }
    }

    /// Shared prologue of the getters.
    #[inline]
    pub(crate) fn get_with(
        &mut self,
        call: Call,
        f: impl FnOnce(&Values) -> Result<(), String>,
    ) -> Status {
        if let Err(s) = self.check(call) {
            return s;
        }
        if let Err(s) = self.preview_outputs(call) {
            return s;
        }
        match f(&self.values) {
            Ok(()) => Status::Ok,
            Err(e) => self.fail(call, Status::Error, &e),
        }
    }

    /// `fmi2SetReal`: a non-finite input is stored and answered with `fmi2Warning`.
    pub(crate) fn set_reals(&mut self, vrs: &[u32], xs: &[f64]) -> Status {
        let mut warning = None;
        let status = self.set_with(Call::SetReal, |v, init| {
            warning = v.set_reals_checked(vrs, xs, init)?;
            Ok(())
        });
        match warning {
            Some(w) if status == Status::Ok => self.fail(Call::SetReal, Status::Warning, &w),
            _ => status,
        }
    }
    pub(crate) fn set_integers(&mut self, vrs: &[u32], xs: &[i32]) -> Status {
        self.set_with(Call::SetInteger, |v, init| {
            v.set_integers_checked(vrs, xs, init)
        })
    }
    pub(crate) fn set_booleans(&mut self, vrs: &[u32], xs: impl Fn(usize) -> bool) -> Status {
        self.set_with(Call::SetBoolean, |v, init| {
            v.set_booleans_checked(vrs, xs, init)
        })
    }
    pub(crate) fn set_strings(&mut self, vrs: &[u32], xs: &[&CStr]) -> Status {
        self.set_with(Call::SetString, |v, init| {
            v.set_strings_checked(vrs, xs, init)
        })
    }
    pub(crate) fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        self.get_with(Call::GetReal, |v| v.get_reals(vrs, out))
    }
    pub(crate) fn get_integers(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get_with(Call::GetInteger, |v| v.get_integers(vrs, out))
    }
    pub(crate) fn get_booleans(&mut self, vrs: &[u32], put: impl FnMut(usize, bool)) -> Status {
        self.get_with(Call::GetBoolean, |v| v.get_booleans(vrs, put))
    }
}
