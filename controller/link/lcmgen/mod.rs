//! The LCM code generator of naodrl-link: `.lcm` files in, Rust message types out.
//!
//! `build.rs` runs it over `lcm/*.lcm` and the crate `include!`s the result, so a message
//! type cannot drift from its definition. It reads the subset of the LCM type specification
//! that lcm-gen reads, enums aside ([`parse`]), computes lcm-gen's fingerprints ([`hash`]) and
//! writes one documented struct per LCM struct with its codec ([`emit`]). The crate's tests
//! include this module too, to test the generator itself.

mod emit;
mod hash;
mod parse;
#[cfg(test)]
mod tests;

use std::collections::BTreeMap;
use std::fmt;

/// Why the `.lcm` files could not be turned into Rust.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error {
    /// The `.lcm` file.
    pub file: String,
    /// The line the problem is on (1-based).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl Error {
    fn at(file: &str, line: usize, message: String) -> Self {
        Self {
            file: file.to_owned(),
            line,
            message,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.file, self.line, self.message)
    }
}

/// The Rust source of the types in `files` (name and text of each `.lcm` file); `crate_path`
/// is where the generated code finds the `lcm` module (`crate::lcm`).
pub fn generate(files: &[(String, String)], crate_path: &str) -> Result<String, Error> {
    let mut structs = Vec::new();
    for (name, text) in files {
        structs.extend(parse::parse_file(name, text)?);
    }
    let mut types = BTreeMap::new();
    for s in &structs {
        if let Some(prior) = types.insert(s.full_name(), s) {
            let message = format!(
                "{} is declared again (first in {})",
                s.full_name(),
                prior.file
            );
            return Err(Error::at(&s.file, s.decl.line, message));
        }
    }
    emit::check(&structs, &types)?;
    let fingerprints = structs
        .iter()
        .map(|s| hash::fingerprint(&s.full_name(), &types))
        .collect::<Vec<_>>();
    Ok(emit::emit(&structs, &fingerprints, &types, crate_path))
}
