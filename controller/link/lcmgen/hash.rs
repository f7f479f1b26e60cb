//! LCM type fingerprints, as lcm-gen computes them.
//!
//! A struct's base hash starts at `0x12345678` and absorbs, member by member, the member's
//! name, its type name if the type is primitive, the number of dimensions, and for each
//! dimension its mode (0 constant, 1 variable) and its size as written. The struct's own name
//! is not hashed, so a renamed type keeps its fingerprint. The fingerprint adds the
//! fingerprints of the struct-typed members' types (0 for a type already being hashed, so
//! recursive types end) to the base hash and rotates the sum left by one bit.

use std::collections::BTreeMap;

use super::parse::{Dim, Struct, Type};

/// lcm-gen's step: `((v << 8) ^ (v >> 55)) + c`, signed, with `c` a C `char`.
fn update(v: i64, c: u8) -> i64 {
    ((v << 8) ^ (v >> 55)).wrapping_add(i64::from(c as i8))
}

/// A string's length (as a `char`), then its bytes.
fn update_str(v: i64, s: &str) -> i64 {
    s.bytes().fold(update(v, s.len() as u8), update)
}

/// The hash of a struct's own members.
pub fn base_hash(s: &Struct) -> i64 {
    s.members.iter().fold(0x1234_5678, |mut v, m| {
        v = update_str(v, &m.decl.name);
        if let Type::Prim(p) = m.ty {
            v = update_str(v, p.lcm_name());
        }
        v = update(v, m.dims.len() as u8);
        for d in &m.dims {
            v = match d {
                Dim::Const(text, _) => update_str(update(v, 0), text),
                Dim::Var(name) => update_str(update(v, 1), name),
            };
        }
        v
    })
}

/// The fingerprint of the struct `name` among `types` (by full name), which hold every type
/// it uses.
pub fn fingerprint(name: &str, types: &BTreeMap<String, &Struct>) -> u64 {
    fn recursive<'a>(
        name: &'a str,
        types: &BTreeMap<String, &'a Struct>,
        parents: &mut Vec<&'a str>,
    ) -> u64 {
        if parents.contains(&name) {
            return 0;
        }
        let s = types[name];
        parents.push(name);
        let mut h = base_hash(s) as u64;
        for m in &s.members {
            if let Type::Struct(t) = &m.ty {
                h = h.wrapping_add(recursive(t, types, parents));
            }
        }
        parents.pop();
        h.rotate_left(1)
    }
    recursive(name, types, &mut Vec::new())
}
