//! LCM type fingerprints, computed at compile time exactly as lcm-gen computes them.
//!
//! The base hash starts at `0x12345678`; for each member, in order, it absorbs the member's
//! name, its type name if the type is primitive, the number of dimensions, and for each
//! dimension its mode (0 constant, 1 variable) and its size text. The struct's own name is not
//! hashed, so renaming a type keeps its fingerprint. A type with no nested struct members has
//! the fingerprint `rotate_left(base, 1)`.

/// One array dimension of an LCM member.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// A constant size, written as in the `.lcm` file (e.g. `"3"`).
    Const(&'static str),
    /// A size given by an earlier integer member (e.g. `"n_state"`).
    Var(&'static str),
}

/// One member of an LCM struct, as declared in its `.lcm` file (primitive types only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Member {
    /// The member name.
    pub name: &'static str,
    /// The primitive type name (`int32_t`, `double`, `string`, `boolean`, ...).
    pub ty: &'static str,
    /// The array dimensions, empty for a scalar.
    pub dims: &'static [Dim],
}

impl Member {
    /// A scalar member.
    pub const fn scalar(name: &'static str, ty: &'static str) -> Self {
        Self {
            name,
            ty,
            dims: &[],
        }
    }

    /// An array member.
    pub const fn array(name: &'static str, ty: &'static str, dims: &'static [Dim]) -> Self {
        Self { name, ty, dims }
    }
}

/// lcm-gen's hash step: `((v << 8) ^ (v >> 55)) + c` with signed 64-bit arithmetic and `c`
/// taken as a C `char` (signed).
pub const fn hash_update(v: i64, c: u8) -> i64 {
    (v.wrapping_shl(8) ^ (v >> 55)).wrapping_add(c as i8 as i64)
}

/// lcm-gen's string hash: the length (as a `char`) and then each byte.
pub const fn hash_str(mut v: i64, s: &str) -> i64 {
    let b = s.as_bytes();
    v = hash_update(v, b.len() as u8);
    let mut i = 0;
    while i < b.len() {
        v = hash_update(v, b[i]);
        i += 1;
    }
    v
}

/// The base hash of a struct whose members are all primitive.
pub const fn base_hash(members: &[Member]) -> i64 {
    let mut v: i64 = 0x1234_5678;
    let mut i = 0;
    while i < members.len() {
        let m = &members[i];
        v = hash_str(v, m.name);
        v = hash_str(v, m.ty);
        v = hash_update(v, m.dims.len() as u8);
        let mut j = 0;
        while j < m.dims.len() {
            let (mode, size) = match m.dims[j] {
                Dim::Const(s) => (0u8, s),
                Dim::Var(s) => (1u8, s),
            };
            v = hash_update(v, mode);
            v = hash_str(v, size);
            j += 1;
        }
        i += 1;
    }
    v
}

/// The fingerprint written at the head of every message: the base hash rotated left by one.
pub const fn fingerprint(members: &[Member]) -> u64 {
    (base_hash(members) as u64).rotate_left(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// LCM's own example type, `exlcm.example_t`, whose base hash `0x1baa9e29b0fbaa8b` appears
    /// in the Java class lcm-gen generates for it (`LCM_FINGERPRINT_BASE`).
    const EXAMPLE_T: &[Member] = &[
        Member::scalar("timestamp", "int64_t"),
        Member::array("position", "double", &[Dim::Const("3")]),
        Member::array("orientation", "double", &[Dim::Const("4")]),
        Member::scalar("num_ranges", "int32_t"),
        Member::array("ranges", "int16_t", &[Dim::Var("num_ranges")]),
        Member::scalar("name", "string"),
        Member::scalar("enabled", "boolean"),
    ];

    #[test]
    fn known_answer_lcm_example_t() {
        assert_eq!(base_hash(EXAMPLE_T) as u64, 0x1baa_9e29_b0fb_aa8b);
        assert_eq!(
            fingerprint(EXAMPLE_T),
            0x1baa_9e29_b0fb_aa8b_u64.rotate_left(1)
        );
    }

    #[test]
    fn hash_update_shifts_arithmetically() {
        // A negative v: v >> 55 is all ones, so the xor flips the low byte pattern.
        assert_eq!(hash_update(-1, 0), (-256i64) ^ -1);
        assert_eq!(hash_update(1, 5), 256 + 5);
        // A byte >= 0x80 counts as a negative char.
        assert_eq!(hash_update(0, 0xff), -1);
    }

    #[test]
    fn member_order_and_names_matter() {
        let a = [Member::scalar("a", "double"), Member::scalar("b", "double")];
        let b = [Member::scalar("b", "double"), Member::scalar("a", "double")];
        let c = [Member::scalar("a", "double"), Member::scalar("b", "float")];
        assert_ne!(fingerprint(&a), fingerprint(&b));
        assert_ne!(fingerprint(&a), fingerprint(&c));
    }
}
