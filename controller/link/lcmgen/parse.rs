//! The `.lcm` language as lcm-gen reads it: `package`, `struct`, members of the primitive or
//! struct types with constant or member-sized dimensions, and `const`s.
//!
//! The comments right before a `struct`, a member or a `const` are its documentation, as
//! lcm-gen attaches them; a comment at the end of a member's line documents the next one.

use super::Error;

/// LCM's primitive types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prim {
    Int8,
    Int16,
    Int32,
    Int64,
    Byte,
    Float,
    Double,
    String,
    Boolean,
}

impl Prim {
    const ALL: [Prim; 9] = [
        Prim::Int8,
        Prim::Int16,
        Prim::Int32,
        Prim::Int64,
        Prim::Byte,
        Prim::Float,
        Prim::Double,
        Prim::String,
        Prim::Boolean,
    ];

    fn from_name(name: &str) -> Option<Prim> {
        Self::ALL.into_iter().find(|p| p.lcm_name() == name)
    }

    /// The name in `.lcm` files, which the fingerprint hashes.
    pub fn lcm_name(self) -> &'static str {
        match self {
            Prim::Int8 => "int8_t",
            Prim::Int16 => "int16_t",
            Prim::Int32 => "int32_t",
            Prim::Int64 => "int64_t",
            Prim::Byte => "byte",
            Prim::Float => "float",
            Prim::Double => "double",
            Prim::String => "string",
            Prim::Boolean => "boolean",
        }
    }

    /// The Rust type.
    pub fn rust(self) -> &'static str {
        match self {
            Prim::Int8 => "i8",
            Prim::Int16 => "i16",
            Prim::Int32 => "i32",
            Prim::Int64 => "i64",
            Prim::Byte => "u8",
            Prim::Float => "f32",
            Prim::Double => "f64",
            Prim::String => "String",
            Prim::Boolean => "bool",
        }
    }

    /// The fewest bytes one value takes on the wire (a string: its length and the NUL).
    pub fn min_size(self) -> usize {
        match self {
            Prim::Int8 | Prim::Byte | Prim::Boolean => 1,
            Prim::Int16 => 2,
            Prim::Int32 | Prim::Float => 4,
            Prim::String => 5,
            Prim::Int64 | Prim::Double => 8,
        }
    }

    /// Whether a member of this type may size an array.
    pub fn is_length(self) -> bool {
        matches!(self, Prim::Int8 | Prim::Int16 | Prim::Int32 | Prim::Int64)
    }
}

/// A member's type: primitive, or a struct by its full name (`package.name`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Type {
    Prim(Prim),
    Struct(String),
}

/// One array dimension.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Dim {
    /// A constant size: the text as written (the fingerprint hashes it) and its value.
    Const(String, usize),
    /// A size given by an earlier integer member.
    Var(String),
}

/// What every declaration has: its name, the comment above it and its line.
#[derive(Debug, Clone)]
pub struct Decl {
    pub(super) name: String,
    pub(super) doc: Option<String>,
    pub(super) line: usize,
}

/// A member of a struct.
#[derive(Debug, Clone)]
pub struct Member {
    pub(super) decl: Decl,
    pub(super) ty: Type,
    pub(super) dims: Vec<Dim>,
}

/// A `const` of a struct, its value already a Rust literal.
#[derive(Debug, Clone)]
pub struct Const {
    pub(super) decl: Decl,
    pub(super) ty: Prim,
    pub(super) value: String,
}

/// A struct as declared, in `file` of `package`.
#[derive(Debug, Clone)]
pub struct Struct {
    pub(super) decl: Decl,
    pub(super) file: String,
    pub(super) package: String,
    pub(super) consts: Vec<Const>,
    pub(super) members: Vec<Member>,
}

impl Struct {
    /// `package.name`, or `name` outside any package.
    pub fn full_name(&self) -> String {
        qualify(&self.package, &self.decl.name)
    }
}

fn qualify(package: &str, name: &str) -> String {
    if package.is_empty() {
        name.to_owned()
    } else {
        format!("{package}.{name}")
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    Punct(char),
}

impl std::fmt::Display for Tok {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Tok::Word(w) => write!(f, "`{w}`"),
            Tok::Punct(c) => write!(f, "`{c}`"),
        }
    }
}

/// A token with the comments right before it.
#[derive(Debug)]
struct Token {
    tok: Tok,
    line: usize,
    doc: Option<String>,
}

const PUNCT: &str = "{}[];,=";

fn is_word_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || "_.-+".contains(c)
}

/// A block comment's lines, each without its leading `*`s and the space after them.
fn block_comment(body: &str) -> String {
    let lines: Vec<&str> = body
        .lines()
        .map(|l| {
            let l = l.trim_start().trim_start_matches('*');
            l.strip_prefix(' ').unwrap_or(l).trim_end()
        })
        .collect();
    let first = lines
        .iter()
        .position(|l| !l.is_empty())
        .unwrap_or(lines.len());
    let last = lines
        .iter()
        .rposition(|l| !l.is_empty())
        .map_or(first, |i| i + 1);
    lines[first..last].join("\n")
}

fn tokenize(file: &str, text: &str) -> Result<Vec<Token>, Error> {
    let err = |line, message: String| Error::at(file, line, message);
    let mut out = Vec::new();
    let mut comments: Vec<String> = Vec::new();
    let mut line = 1;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if c == '\n' {
            line += 1;
            rest = &rest[1..];
        } else if c.is_whitespace() {
            rest = &rest[c.len_utf8()..];
        } else if let Some(after) = rest.strip_prefix("//") {
            let end = after.find('\n').unwrap_or(after.len());
            let body = after[..end].trim_start_matches('/').trim_start_matches(' ');
            comments.push(body.trim_end().to_owned());
            rest = &after[end..];
        } else if let Some(after) = rest.strip_prefix("/*") {
            let end = after
                .find("*/")
                .ok_or_else(|| err(line, "unterminated /* comment".into()))?;
            comments.push(block_comment(&after[..end]));
            line += after[..end].matches('\n').count();
            rest = &after[end + 2..];
        } else {
            let (tok, len) = if PUNCT.contains(c) {
                (Tok::Punct(c), 1)
            } else if is_word_char(c) {
                let len = rest.find(|c| !is_word_char(c)).unwrap_or(rest.len());
                (Tok::Word(rest[..len].to_owned()), len)
            } else {
                return Err(err(line, format!("unexpected character {c:?}")));
            };
            let doc = (!comments.is_empty()).then(|| comments.join("\n"));
            comments.clear();
            out.push(Token { tok, line, doc });
            rest = &rest[len..];
        }
    }
    Ok(out)
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// An integer as C's `strtoll(s, _, 0)` reads it: a sign, then `0x` hex, `0` octal or decimal.
fn parse_int(s: &str) -> Option<i128> {
    let (neg, digits) = match s.as_bytes().first() {
        Some(b'-') => (true, &s[1..]),
        Some(b'+') => (false, &s[1..]),
        _ => (false, s),
    };
    let (radix, digits) = if let Some(hex) = digits
        .strip_prefix("0x")
        .or_else(|| digits.strip_prefix("0X"))
    {
        (16, hex)
    } else if digits.len() > 1 && digits.starts_with('0') {
        (8, &digits[1..])
    } else {
        (10, digits)
    };
    if digits.is_empty() || !digits.chars().all(|c| c.is_digit(radix)) {
        return None;
    }
    let v = i128::from_str_radix(digits, radix).ok()?;
    Some(if neg { -v } else { v })
}

/// The Rust literal of a constant's value, checked against its type's range.
fn const_value(ty: Prim, text: &str) -> Result<String, String> {
    let int = |min: i128, max: i128| match parse_int(text) {
        Some(v) if (min..=max).contains(&v) => Ok(v.to_string()),
        Some(_) => Err(format!("{text} is out of range for {}", ty.lcm_name())),
        None => Err(format!("{text} is not an integer")),
    };
    let float = |max: f64| match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v.abs() <= max => Ok(v),
        Ok(_) => Err(format!("{text} is out of range for {}", ty.lcm_name())),
        Err(_) => Err(format!("{text} is not a number")),
    };
    match ty {
        Prim::Int8 => int(i8::MIN.into(), i8::MAX.into()),
        Prim::Int16 => int(i16::MIN.into(), i16::MAX.into()),
        Prim::Int32 => int(i32::MIN.into(), i32::MAX.into()),
        Prim::Int64 => int(i64::MIN.into(), i64::MAX.into()),
        // f32 and f64 print as the shortest literal that reads back the same value.
        Prim::Float => float(f32::MAX.into()).map(|v| format!("{:?}", v as f32)),
        Prim::Double => float(f64::MAX).map(|v| format!("{v:?}")),
        _ => Err(format!("a const cannot be of type {}", ty.lcm_name())),
    }
}

struct Parser<'a> {
    file: &'a str,
    tokens: Vec<Token>,
    pos: usize,
    package: String,
}

impl Parser<'_> {
    fn line(&self) -> usize {
        self.tokens
            .get(self.pos)
            .or(self.tokens.last())
            .map_or(1, |t| t.line)
    }

    fn error(&self, message: String) -> Error {
        Error::at(self.file, self.line(), message)
    }

    fn peek(&self) -> Option<&Tok> {
        self.tokens.get(self.pos).map(|t| &t.tok)
    }

    /// The next token and the comments before it.
    fn next(&mut self, what: &str) -> Result<(Tok, Option<String>), Error> {
        let line = self.line();
        let t = self
            .tokens
            .get_mut(self.pos)
            .ok_or_else(|| Error::at(self.file, line, format!("end of file, expected {what}")))?;
        self.pos += 1;
        Ok((t.tok.clone(), t.doc.take()))
    }

    fn word(&mut self, what: &str) -> Result<(String, Option<String>), Error> {
        match self.next(what)? {
            (Tok::Word(w), doc) => Ok((w, doc)),
            (tok, _) => {
                self.pos -= 1;
                Err(self.error(format!("expected {what}, found {tok}")))
            }
        }
    }

    fn name(&mut self, what: &str) -> Result<String, Error> {
        let (w, _) = self.word(what)?;
        if is_identifier(&w) {
            Ok(w)
        } else {
            self.pos -= 1;
            Err(self.error(format!("`{w}` is not a valid {what}")))
        }
    }

    fn expect(&mut self, c: char) -> Result<(), Error> {
        match self.next(&format!("`{c}`"))? {
            (Tok::Punct(p), _) if p == c => Ok(()),
            (tok, _) => {
                self.pos -= 1;
                Err(self.error(format!("expected `{c}`, found {tok}")))
            }
        }
    }

    fn eat(&mut self, c: char) -> bool {
        let hit = self.peek() == Some(&Tok::Punct(c));
        if hit {
            self.pos += 1;
        }
        hit
    }

    fn file(mut self) -> Result<Vec<Struct>, Error> {
        let mut structs = Vec::new();
        while self.pos < self.tokens.len() {
            let line = self.line();
            match self.word("`package` or `struct`")? {
                (w, _) if w == "package" => {
                    let (name, _) = self.word("a package name")?;
                    if !name.split('.').all(is_identifier) {
                        self.pos -= 1;
                        return Err(self.error(format!("`{name}` is not a package name")));
                    }
                    self.package = name;
                    self.expect(';')?;
                }
                (w, doc) if w == "struct" => structs.push(self.structure(line, doc)?),
                (w, _) => {
                    self.pos -= 1;
                    return Err(self.error(format!("expected `package` or `struct`, found `{w}`")));
                }
            }
        }
        Ok(structs)
    }

    fn structure(&mut self, line: usize, doc: Option<String>) -> Result<Struct, Error> {
        let name = self.name("struct name")?;
        let mut s = Struct {
            decl: Decl { name, doc, line },
            file: self.file.to_owned(),
            package: self.package.clone(),
            consts: Vec::new(),
            members: Vec::new(),
        };
        self.expect('{')?;
        while !self.eat('}') {
            let line = self.line();
            let (first, doc) = self.word("a member or `const`")?;
            if first == "const" {
                self.constants(&mut s, doc)?;
            } else {
                self.members(&mut s, line, first, doc)?;
            }
        }
        Ok(s)
    }

    fn check_new_name(&mut self, s: &Struct, name: &str) -> Result<(), Error> {
        let taken = s.members.iter().any(|m| m.decl.name == name)
            || s.consts.iter().any(|c| c.decl.name == name);
        if taken {
            self.pos -= 1;
            return Err(self.error(format!("duplicate member name `{name}`")));
        }
        Ok(())
    }

    fn constants(&mut self, s: &mut Struct, mut doc: Option<String>) -> Result<(), Error> {
        let (ty_name, _) = self.word("a const type")?;
        let ty = match Prim::from_name(&ty_name) {
            Some(p) if p.is_length() || matches!(p, Prim::Float | Prim::Double) => p,
            _ => {
                self.pos -= 1;
                return Err(self.error(format!("`{ty_name}` is not a valid const type")));
            }
        };
        loop {
            let line = self.line();
            let name = self.name("const name")?;
            self.check_new_name(s, &name)?;
            self.expect('=')?;
            let (text, _) = self.word("a const value")?;
            let value = const_value(ty, &text).map_err(|m| Error::at(self.file, line, m))?;
            let decl = Decl {
                name,
                doc: doc.take(),
                line,
            };
            s.consts.push(Const { decl, ty, value });
            if !self.eat(',') {
                return self.expect(';');
            }
        }
    }

    fn members(
        &mut self,
        s: &mut Struct,
        line: usize,
        ty_name: String,
        mut doc: Option<String>,
    ) -> Result<(), Error> {
        let ty = match Prim::from_name(&ty_name) {
            Some(p) => Type::Prim(p),
            None if ty_name.split('.').all(is_identifier) => {
                Type::Struct(if ty_name.contains('.') {
                    ty_name
                } else {
                    qualify(&self.package, &ty_name)
                })
            }
            None => {
                return Err(Error::at(
                    self.file,
                    line,
                    format!("`{ty_name}` is not a type"),
                ))
            }
        };
        loop {
            let line = self.line();
            let name = self.name("member name")?;
            self.check_new_name(s, &name)?;
            let mut dims = Vec::new();
            while self.eat('[') {
                dims.push(self.dimension(s)?);
                self.expect(']')?;
            }
            let decl = Decl {
                name,
                doc: doc.take(),
                line,
            };
            let ty = ty.clone();
            s.members.push(Member { decl, ty, dims });
            if !self.eat(',') {
                return self.expect(';');
            }
        }
    }

    fn dimension(&mut self, s: &Struct) -> Result<Dim, Error> {
        let (size, _) = self.word("an array size")?;
        if size.starts_with(|c: char| c.is_ascii_digit()) {
            return match parse_int(&size).map(usize::try_from) {
                Some(Ok(n)) if n > 0 => Ok(Dim::Const(size, n)),
                _ => {
                    self.pos -= 1;
                    Err(self.error(format!("array size `{size}` must be a positive integer")))
                }
            };
        }
        let sizer = s.members.iter().find(|m| m.decl.name == size);
        match sizer {
            Some(m) if m.dims.is_empty() && matches!(m.ty, Type::Prim(p) if p.is_length()) => {
                Ok(Dim::Var(size))
            }
            Some(_) => {
                self.pos -= 1;
                Err(self.error(format!(
                    "array size `{size}` must be a scalar integer member"
                )))
            }
            None => {
                self.pos -= 1;
                Err(self.error(format!("array size `{size}` is not an earlier member")))
            }
        }
    }
}

/// The structs of one `.lcm` file.
pub fn parse_file(file: &str, text: &str) -> Result<Vec<Struct>, Error> {
    Parser {
        file,
        tokens: tokenize(file, text)?,
        pos: 0,
        package: String::new(),
    }
    .file()
}
