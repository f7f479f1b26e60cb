//! The Rust side: one struct per LCM struct, its `LcmMessage` and `LcmValue` impls.
//!
//! A member is a field of the same name, a fixed dimension an array (`[T; N]`), a variable
//! one a `Vec`. A length member that only ever sizes the outermost dimension of arrays is
//! not a field: it is written from the first such array's length, and every array it sizes
//! must have that length. A length member that sizes an inner dimension is a field, checked
//! the same way. The `.lcm` comments are the doc comments, so every struct, member and const
//! must have one (a derived length member excepted).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;

use super::parse::{Dim, Member, Prim, Struct, Type};
use super::Error;

/// serde's and `Default`'s arrays stop at 32 elements.
const MAX_FIXED: usize = 32;

const KEYWORDS: &[&str] = &[
    "abstract", "as", "async", "await", "become", "box", "break", "const", "continue", "do", "dyn",
    "else", "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl", "in", "let",
    "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref", "return",
    "static", "struct", "trait", "true", "try", "type", "typeof", "unsafe", "unsized", "use",
    "virtual", "where", "while", "yield",
];

/// The Rust name of an LCM struct: `robot_state_t` is `RobotState`.
fn rust_name(name: &str) -> String {
    let base = name.strip_suffix("_t").unwrap_or(name);
    base.split('_')
        .flat_map(|part| {
            let mut c = part.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase())
                .into_iter()
                .chain(c)
        })
        .collect()
}

/// A member's Rust identifier (a raw one for a keyword).
fn ident(name: &str) -> String {
    if KEYWORDS.contains(&name) {
        format!("r#{name}")
    } else {
        name.to_owned()
    }
}

/// What each length member of a struct sizes.
#[derive(Default)]
struct Lengths {
    /// Not a field: the length member and the first array whose length it is.
    derived: BTreeMap<String, String>,
    /// Sizes an inner dimension somewhere: a field.
    kept: BTreeSet<String>,
    /// The fewest bytes an element of the outermost dimension takes, least over its arrays
    /// (0 when an inner dimension is variable), to bound a length read from the wire.
    elem_size: BTreeMap<String, usize>,
}

struct Ctx<'a> {
    types: &'a BTreeMap<String, &'a Struct>,
}

impl Ctx<'_> {
    fn min_size(&self, ty: &Type) -> usize {
        match ty {
            Type::Prim(p) => p.min_size(),
            Type::Struct(t) => self.types[t]
                .members
                .iter()
                .map(|m| self.member_min_size(&m.ty, &m.dims))
                .sum(),
        }
    }

    /// A member's fewest bytes: 0 once a dimension is variable (so that a type holding
    /// itself through a `Vec` is not recursed into).
    fn member_min_size(&self, ty: &Type, dims: &[Dim]) -> usize {
        let mut n = 1;
        for d in dims {
            match d {
                Dim::Const(_, k) => n *= k,
                Dim::Var(_) => return 0,
            }
        }
        n * self.min_size(ty)
    }

    fn lengths(&self, s: &Struct) -> Lengths {
        let mut l = Lengths::default();
        for m in &s.members {
            for (i, d) in m.dims.iter().enumerate() {
                let Dim::Var(name) = d else { continue };
                if i > 0 {
                    l.kept.insert(name.clone());
                    continue;
                }
                l.derived
                    .entry(name.clone())
                    .or_insert_with(|| m.decl.name.clone());
                let size = self.member_min_size(&m.ty, &m.dims[1..]);
                let e = l.elem_size.entry(name.clone()).or_insert(size);
                *e = (*e).min(size);
            }
        }
        for k in &l.kept {
            l.derived.remove(k);
            l.elem_size.insert(k.clone(), 0);
        }
        l
    }

    fn is_copy(&self, s: &Struct) -> bool {
        s.members.iter().all(|m| {
            m.dims.iter().all(|d| matches!(d, Dim::Const(..)))
                && match &m.ty {
                    Type::Prim(p) => *p != Prim::String,
                    Type::Struct(t) => self.is_copy(self.types[t]),
                }
        })
    }

    fn rust_type(&self, m: &Member) -> String {
        let base = match &m.ty {
            Type::Prim(p) => p.rust().to_owned(),
            Type::Struct(t) => rust_name(&self.types[t].decl.name),
        };
        m.dims.iter().rev().fold(base, |inner, d| match d {
            Dim::Const(_, n) => format!("[{inner}; {n}]"),
            Dim::Var(_) => format!("Vec<{inner}>"),
        })
    }
}

/// Checks what lcm-gen leaves to the languages: known types, sizes Rust can hold, names Rust
/// can spell, and the documentation `#![deny(missing_docs)]` asks for.
pub fn check(structs: &[Struct], types: &BTreeMap<String, &Struct>) -> Result<(), Error> {
    for s in structs {
        for m in &s.members {
            match &m.ty {
                Type::Struct(t) if !types.contains_key(t) => {
                    return Err(Error::at(&s.file, m.decl.line, format!("unknown type {t}")));
                }
                _ => {}
            }
        }
    }
    let ctx = Ctx { types };
    check_finite(structs, &ctx)?;
    let mut names = BTreeMap::new();
    for s in structs {
        let err = |line, message: String| Err(Error::at(&s.file, line, message));
        let full = s.full_name();
        let rust = rust_name(&s.decl.name);
        if !rust.starts_with(|c: char| c.is_ascii_alphabetic()) {
            return err(s.decl.line, format!("{full} has no Rust name (`{rust}`)"));
        }
        if let Some(other) = names.insert(rust.clone(), full.clone()) {
            return err(
                s.decl.line,
                format!("{full} and {other} are both `{rust}` in Rust"),
            );
        }
        if s.decl.doc.is_none() {
            return err(s.decl.line, format!("{full} has no comment above `struct`"));
        }
        let lengths = ctx.lengths(s);
        for m in &s.members {
            if ["self", "Self", "super", "crate"].contains(&m.decl.name.as_str()) {
                return err(
                    m.decl.line,
                    format!("`{}` cannot be a Rust field", m.decl.name),
                );
            }
            for d in &m.dims {
                if let Dim::Const(_, n) = d {
                    if *n > MAX_FIXED {
                        let message =
                            format!("{}: {n} elements, more than {MAX_FIXED}", m.decl.name);
                        return err(m.decl.line, message);
                    }
                }
            }
            if m.decl.doc.is_none() && !lengths.derived.contains_key(&m.decl.name) {
                return err(
                    m.decl.line,
                    format!("{full}.{} has no comment above it", m.decl.name),
                );
            }
        }
        if let Some(c) = s.consts.iter().find(|c| c.decl.doc.is_none()) {
            return err(
                c.decl.line,
                format!("{full}.{} has no comment above it", c.decl.name),
            );
        }
    }
    Ok(())
}

/// A struct that holds itself other than through a `Vec` would be infinitely large.
fn check_finite(structs: &[Struct], ctx: &Ctx<'_>) -> Result<(), Error> {
    fn visit<'a>(
        name: &'a str,
        ctx: &Ctx<'a>,
        path: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Result<(), Error> {
        if done.contains(name) {
            return Ok(());
        }
        let s = ctx.types[name];
        if path.contains(&name) {
            let message = format!("{name} contains itself without a variable-length array");
            return Err(Error::at(&s.file, s.decl.line, message));
        }
        path.push(name);
        for m in &s.members {
            if let Type::Struct(t) = &m.ty {
                if m.dims.iter().all(|d| matches!(d, Dim::Const(..))) {
                    visit(t, ctx, path, done)?;
                }
            }
        }
        path.pop();
        done.insert(name);
        Ok(())
    }
    let mut done = BTreeSet::new();
    for s in structs {
        if let Some((name, _)) = ctx.types.get_key_value(&s.full_name()) {
            visit(name, ctx, &mut Vec::new(), &mut done)?;
        }
    }
    Ok(())
}

/// The `#[allow]` an item needs where `.lcm` names are not in Rust's case.
fn allow(needed: bool, lint: &str) -> String {
    if needed {
        format!("#[allow({lint})]\n")
    } else {
        String::new()
    }
}

fn doc(out: &mut String, indent: &str, text: &str) {
    for line in text.lines() {
        if line.is_empty() {
            let _ = writeln!(out, "{indent}///");
        } else {
            let _ = writeln!(out, "{indent}/// {line}");
        }
    }
}

/// A hex literal in groups of four digits.
fn hex(v: u64) -> String {
    let digits = format!("{v:016x}");
    let groups: Vec<&str> = (0..4).map(|i| &digits[i * 4..i * 4 + 4]).collect();
    format!("0x{}", groups.join("_"))
}

/// Writes the array `place` (a field at depth 0, a reference in a loop below) of dimensions
/// `dims`; `sizes` names a length member's value, `None` for the array it is derived from.
fn encode_array(
    out: &mut String,
    depth: usize,
    m: &Member,
    place: &str,
    dims: &[Dim],
    sizes: &dyn Fn(&str, &str) -> Option<String>,
    p: &str,
) {
    let indent = "        ".to_owned() + &"    ".repeat(depth);
    let what = &m.decl.name;
    let borrow = if depth > 0 {
        place.to_owned()
    } else {
        format!("&{place}")
    };
    if dims.iter().all(|d| matches!(d, Dim::Const(..))) {
        let _ = writeln!(out, "{indent}w.put(\"{what}\", {borrow})?;");
        return;
    }
    if let Some(size) = match &dims[0] {
        Dim::Var(s) => sizes(s, if depth == 0 { what } else { "" }),
        Dim::Const(..) => None,
    } {
        let _ = writeln!(
            out,
            "{indent}{p}::check_len(\"{what}\", {place}.len(), {size})?;"
        );
    }
    if dims[1..].iter().all(|d| matches!(d, Dim::Const(..))) {
        let _ = writeln!(out, "{indent}w.put_all(\"{what}\", {borrow})?;");
    } else {
        let item = format!("m_{depth}");
        let _ = writeln!(out, "{indent}for {item} in {borrow} {{");
        encode_array(out, depth + 1, m, &item, &dims[1..], sizes, p);
        let _ = writeln!(out, "{indent}}}");
    }
}

/// The expression that reads an array of dimensions `dims`.
fn decode_array(dims: &[Dim]) -> String {
    if dims.iter().all(|d| matches!(d, Dim::Const(..))) {
        return "r.get()".to_owned();
    }
    let inner = decode_array(&dims[1..]);
    match &dims[0] {
        Dim::Var(s) => format!("r.get_vec(len_{s}, |r| {inner})"),
        Dim::Const(..) => format!("r.get_array(|r| {inner})"),
    }
}

fn emit_struct(out: &mut String, ctx: &Ctx<'_>, s: &Struct, fingerprint: u64, p: &str) {
    let lengths = ctx.lengths(s);
    let rust = rust_name(&s.decl.name);
    let full = s.full_name();
    let fields: Vec<&Member> = s
        .members
        .iter()
        .filter(|m| !lengths.derived.contains_key(&m.decl.name))
        .collect();
    let allow_case = allow(
        s.members
            .iter()
            .any(|m| m.decl.name.contains(char::is_uppercase)),
        "non_snake_case",
    );

    // The struct.
    doc(out, "", s.decl.doc.as_deref().unwrap_or_default());
    let _ = writeln!(
        out,
        "///\n/// LCM type `{full}`, generated from `{}`.",
        s.file
    );
    let copy = if ctx.is_copy(s) { "Copy, " } else { "" };
    let _ = writeln!(
        out,
        "#[derive(Debug, Clone, {copy}PartialEq, Default, serde::Serialize, serde::Deserialize)]\n\
         #[serde(deny_unknown_fields)]\n{allow_case}pub struct {rust} {{"
    );
    for m in &fields {
        doc(out, "    ", m.decl.doc.as_deref().unwrap_or_default());
        let vars: Vec<String> = m
            .dims
            .iter()
            .filter_map(|d| match d {
                Dim::Var(v) => Some(format!("`{v}`")),
                Dim::Const(..) => None,
            })
            .collect();
        if !vars.is_empty() {
            let _ = writeln!(
                out,
                "    ///\n    /// Sized on the wire by {}.",
                vars.join(", ")
            );
        }
        let _ = writeln!(
            out,
            "    pub {}: {},",
            ident(&m.decl.name),
            ctx.rust_type(m)
        );
    }
    out.push_str("}\n\n");

    // Its constants.
    if !s.consts.is_empty() {
        let allow = allow(
            s.consts
                .iter()
                .any(|c| c.decl.name.contains(char::is_lowercase)),
            "non_upper_case_globals",
        );
        let _ = writeln!(out, "{allow}impl {rust} {{");
        for c in &s.consts {
            doc(out, "    ", c.decl.doc.as_deref().unwrap_or_default());
            let _ = writeln!(
                out,
                "    pub const {}: {} = {};",
                c.decl.name,
                c.ty.rust(),
                c.value
            );
        }
        out.push_str("}\n\n");
    }

    // The codec.
    let (w, r) = if s.members.is_empty() {
        ("_w", "_r")
    } else {
        ("w", "r")
    };
    let _ = writeln!(
        out,
        "{allow_case}impl {p}::LcmMessage for {rust} {{\n    \
         const TYPE_NAME: &'static str = \"{full}\";\n    \
         const FINGERPRINT: u64 = {};\n\n    \
         fn encode_members(&self, {w}: &mut {p}::LcmWriter) -> Result<(), {p}::LcmError> {{",
        hex(fingerprint)
    );
    let sizes = |name: &str, array: &str| match lengths.derived.get(name) {
        Some(origin) if origin == array => None,
        Some(_) => Some(format!("m_{name}")),
        None => Some(format!("self.{}", ident(name))),
    };
    for m in &s.members {
        let field = format!("self.{}", ident(&m.decl.name));
        let name = &m.decl.name;
        if let Some(array) = lengths.derived.get(name) {
            let ty = ctx.rust_type(m);
            let _ = writeln!(
                out,
                "        let m_{name}: {ty} = {p}::length(\"{name}\", self.{}.len())?;\n        \
                 w.put(\"{name}\", &m_{name})?;",
                ident(array)
            );
        } else {
            encode_array(out, 0, m, &field, &m.dims, &sizes, p);
        }
    }
    let _ = writeln!(
        out,
        "        Ok(())\n    }}\n\n    \
         fn decode_members({r}: &mut {p}::LcmReader<'_>) -> Result<Self, {p}::LcmError> {{"
    );
    for m in &s.members {
        let name = &m.decl.name;
        if lengths.derived.contains_key(name) || lengths.kept.contains(name) {
            let value = if lengths.kept.contains(name) {
                format!("m_{name}")
            } else {
                "_".into()
            };
            let _ = writeln!(
                out,
                "        let ({value}, len_{name}) = r.get_len::<{}>({})?;",
                ctx.rust_type(m),
                lengths.elem_size[name]
            );
        } else {
            let _ = writeln!(out, "        let m_{name} = {}?;", decode_array(&m.dims));
        }
    }
    out.push_str("        Ok(Self {\n");
    for m in &fields {
        let _ = writeln!(
            out,
            "            {}: m_{},",
            ident(&m.decl.name),
            m.decl.name
        );
    }
    let _ = writeln!(
        out,
        "        }})\n    }}\n}}\n\n\
         impl {p}::LcmValue for {rust} {{\n    \
         fn put(&self, _what: &'static str, w: &mut {p}::LcmWriter) \
         -> Result<(), {p}::LcmError> {{\n        \
         {p}::LcmMessage::encode_members(self, w)\n    }}\n\n    \
         fn get(r: &mut {p}::LcmReader<'_>) -> Result<Self, {p}::LcmError> {{\n        \
         r.nested(<Self as {p}::LcmMessage>::decode_members)\n    }}\n}}\n"
    );
}

/// The Rust source of `structs`, with their `fingerprints`; `p` is the path of the `lcm`
/// module.
pub fn emit(
    structs: &[Struct],
    fingerprints: &[u64],
    types: &BTreeMap<String, &Struct>,
    p: &str,
) -> String {
    let ctx = Ctx { types };
    let mut out =
        String::from("// Generated by controller/link/build.rs from .lcm files: do not edit.\n\n");
    for (s, fp) in structs.iter().zip(fingerprints) {
        emit_struct(&mut out, &ctx, s, *fp, p);
        out.push('\n');
    }
    out
}
