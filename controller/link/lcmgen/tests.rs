//! The generator itself: lcm-gen's fingerprints, where comments go, what the Rust side looks
//! like, and every `.lcm` mistake it refuses.

use std::collections::BTreeMap;

use super::{generate, hash, parse};

const TEST_TYPES: &str = include_str!("test_types.lcm");

fn code(text: &str) -> Result<String, String> {
    generate(&[("t.lcm".into(), text.into())], "crate::lcm").map_err(|e| e.to_string())
}

fn fingerprints(text: &str) -> BTreeMap<String, u64> {
    let structs = parse::parse_file("t.lcm", text).unwrap();
    let types: BTreeMap<String, &parse::Struct> =
        structs.iter().map(|s| (s.full_name(), s)).collect();
    types
        .keys()
        .map(|k| (k.clone(), hash::fingerprint(k, &types)))
        .collect()
}

/// LCM's own example type, `exlcm.example_t`, whose base hash `0x1baa9e29b0fbaa8b` appears in
/// the Java class lcm-gen generates for it (`LCM_FINGERPRINT_BASE`).
#[test]
fn known_answer_lcm_example_t() {
    let text = "package exlcm;\nstruct example_t {\n int64_t timestamp;\n double position[3];\n \
                double orientation[4];\n int32_t num_ranges;\n int16_t ranges[num_ranges];\n \
                string name;\n boolean enabled;\n}\n";
    let s = &parse::parse_file("example_t.lcm", text).unwrap()[0];
    assert_eq!(hash::base_hash(s) as u64, 0x1baa_9e29_b0fb_aa8b);
    assert_eq!(
        fingerprints(text)["exlcm.example_t"],
        0x1baa_9e29_b0fb_aa8b_u64.rotate_left(1)
    );
}

/// Nested and recursive types: `_get_packed_fingerprint()` of lcm-gen's Python classes.
#[test]
fn nested_fingerprints_match_lcm_gen() {
    let fp = fingerprints(TEST_TYPES);
    assert_eq!(fp["naodrl_test.all_types_t"], 0x67f7_1b6a_ad7d_ab36);
    assert_eq!(fp["naodrl_test.point_t"], 0x4e2b_e21a_64c7_4b27);
    assert_eq!(fp["naodrl_test.label_t"], 0x21bf_3709_739d_7a25);
    assert_eq!(fp["naodrl_test.tree_t"], 0x277c_a807_37fc_3570);
}

#[test]
fn the_struct_name_is_not_hashed_but_members_are() {
    let fp = |body: &str| fingerprints(&format!("// T.\nstruct a_t {{ {body} }}"))["a_t"];
    let renamed = fingerprints("// T.\nstruct b_t { double a; double b; }")["b_t"];
    assert_eq!(fp("double a; double b;"), renamed);
    assert_ne!(fp("double a; double b;"), fp("double b; double a;"));
    assert_ne!(fp("double a; double b;"), fp("double a; float b;"));
    assert_ne!(fp("double a[2];"), fp("double a[3];"));
}

#[test]
fn comments_document_the_next_declaration() {
    let text = "package p;\n// The type.\nstruct s_t\n{\n    // About a.\n    int32_t a; // About b,\n    \
                // on two lines.\n    int32_t b;\n    /** A block,\n     * its second line. */\n    \
                double c;\n}\n";
    let s = &parse::parse_file("t.lcm", text).unwrap()[0];
    let docs: Vec<_> = s
        .members
        .iter()
        .map(|m| m.decl.doc.as_deref().unwrap())
        .collect();
    assert_eq!(
        docs,
        [
            "About a.",
            "About b,\non two lines.",
            "A block,\nits second line."
        ]
    );
    assert_eq!(s.decl.doc.as_deref(), Some("The type."));
    let rust = code(text).unwrap();
    assert!(
        rust.contains("    /// About b,\n    /// on two lines.\n    pub b: i32,"),
        "{rust}"
    );
    assert!(rust.contains("/// The type.\n///\n/// LCM type `p.s_t`, generated from `t.lcm`."));
}

#[test]
fn lengths_are_derived_unless_they_size_an_inner_dimension() {
    let rust = code(TEST_TYPES).unwrap();
    for derived in ["n_blob", "rows", "n_path"] {
        assert!(!rust.contains(&format!("pub {derived}:")), "{derived}");
    }
    assert!(rust.contains("pub cols: i32,"));
    assert!(rust.contains("pub grid: Vec<Vec<f64>>,"));
    assert!(rust.contains("pub pairs: [Vec<i64>; 2],"));
    assert!(rust.contains("pub fixed: [[f32; 3]; 2],"));
    assert!(rust.contains("pub r#type: String,"));
    assert!(rust.contains("pub children: Vec<Tree>,"));
    // Only a type of fixed size without strings is Copy.
    let copy =
        code("// C.\nstruct c_t { // X.\n double x[2]; }\n// S.\nstruct s_t { // Y.\n string y; }")
            .unwrap();
    let derive = |name: &str| {
        let head = &copy[..copy.find(&format!("pub struct {name} {{")).unwrap()];
        head.lines()
            .rfind(|l| l.starts_with("#[derive("))
            .unwrap()
            .to_owned()
    };
    assert!(derive("C").contains("Clone, Copy, PartialEq"));
    assert!(derive("S").contains("Clone, PartialEq"));
}

#[test]
fn bad_files_are_errors_with_their_line() {
    let cases = [
        (
            "// S.\nstruct s_t {\n // X.\n foo_t x;\n}",
            "t.lcm:4: unknown type foo_t",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n double x[n];\n}",
            "t.lcm:4: array size `n` is not an earlier member",
        ),
        (
            "// S.\nstruct s_t {\n // N.\n double n;\n // X.\n double x[n];\n}",
            "t.lcm:6: array size `n` must be a scalar integer member",
        ),
        (
            "// S.\nstruct s_t {\n // N.\n int32_t n[2];\n // X.\n double x[n];\n}",
            "t.lcm:6: array size `n` must be a scalar integer member",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n double x[0];\n}",
            "t.lcm:4: array size `0` must be a positive integer",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n double x[33];\n}",
            "t.lcm:4: x: 33 elements, more than 32",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n double x;\n // X again.\n int8_t x;\n}",
            "t.lcm:6: duplicate member name `x`",
        ),
        (
            "// S.\nstruct s_t {\n}\n// S again.\nstruct s_t {\n}",
            "t.lcm:5: s_t is declared again (first in t.lcm)",
        ),
        (
            "struct s_t {\n}",
            "t.lcm:1: s_t has no comment above `struct`",
        ),
        (
            "// S.\nstruct s_t {\n double x;\n}",
            "t.lcm:3: s_t.x has no comment above it",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n double x, y;\n}",
            "t.lcm:4: s_t.y has no comment above it",
        ),
        (
            "// S.\nstruct s_t {\n const int8_t X = 1;\n}",
            "t.lcm:3: s_t.X has no comment above it",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n const int8_t X = 128;\n}",
            "t.lcm:4: 128 is out of range for int8_t",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n const int32_t X = 1.5;\n}",
            "t.lcm:4: 1.5 is not an integer",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n const string X = 1;\n}",
            "t.lcm:4: `string` is not a valid const type",
        ),
        (
            "// S.\nstruct s_t {\n /* X.\n double x;\n}",
            "t.lcm:3: unterminated /* comment",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n double x\n}",
            "t.lcm:5: expected `;`, found `}`",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n double x#;\n}",
            "t.lcm:4: unexpected character '#'",
        ),
        (
            "enum e_t { A, B }",
            "t.lcm:1: expected `package` or `struct`, found `enum`",
        ),
        (
            "// S.\nstruct s_t {\n // X.\n double x;\n",
            "t.lcm:4: end of file, expected a member or `const`",
        ),
        (
            "// S.\nstruct s_t {\n // Me.\n s_t me;\n}",
            "t.lcm:2: s_t contains itself without a variable-length array",
        ),
        (
            "// S.\nstruct s_t {\n // Me.\n int8_t self;\n}",
            "t.lcm:4: `self` cannot be a Rust field",
        ),
        (
            "// A.\nstruct foo_t {\n}\n// B.\nstruct foo {\n}",
            "t.lcm:5: foo and foo_t are both `Foo` in Rust",
        ),
        (
            "// S.\nstruct 2_t {\n}",
            "t.lcm:2: `2_t` is not a valid struct name",
        ),
    ];
    let wrong: Vec<_> = cases
        .iter()
        .filter_map(|(text, want)| {
            let got = code(text).unwrap_err();
            (got != *want).then(|| format!("{text:?}: {got}"))
        })
        .collect();
    assert!(wrong.is_empty(), "{wrong:#?}");
}

#[test]
fn constants_read_as_lcm_gen_reads_them() {
    let rust = code(TEST_TYPES).unwrap();
    assert!(rust.contains("pub const SMALL: i8 = -8;"));
    assert!(rust.contains("pub const MIDDLE: i16 = 32767;"));
    assert!(rust.contains("pub const HUGE: i64 = 9223372036854775807;"));
    assert!(rust.contains("pub const RATIO: f32 = 0.5;"));
    assert!(rust.contains("pub const SCALE: f64 = 0.001;"));
    let octal = code("// S.\nstruct s_t {\n // X.\n const int32_t X = 010, Y = -0x10;\n}");
    assert!(octal.unwrap_err().contains("s_t.Y has no comment"));
    let s =
        &parse::parse_file("t.lcm", "struct s_t { const int32_t X = 010, Y = -0x10; }").unwrap()[0];
    let values: Vec<_> = s.consts.iter().map(|c| c.value.as_str()).collect();
    assert_eq!(values, ["8", "-16"]);
}

#[test]
fn names_in_another_case_are_allowed() {
    let rust =
        code("// S.\nstruct s_t {\n // Big.\n int8_t X;\n // Small.\n const int8_t y = 1;\n}")
            .unwrap();
    assert!(rust.contains("#[allow(non_snake_case)]\npub struct S {"));
    assert!(rust.contains("#[allow(non_snake_case)]\nimpl crate::lcm::LcmMessage for S {"));
    assert!(rust.contains("#[allow(non_upper_case_globals)]\nimpl S {"));
}
