//! Enumeration items named by a Rust enum's own serde names, so that an FMU, its
//! configuration TOML and the scenarios spell each choice one way.

use serde::Serialize;

/// The public name of a unit variant: its serde name.
pub fn name<T: Serialize>(t: &T) -> String {
    match toml::Value::try_from(t) {
        Ok(toml::Value::String(s)) => s,
        other => panic!("{other:?} is not a unit variant"),
    }
}

/// Each of `all` with its name, in order: an Enumeration's items.
pub fn items<T: Serialize + Copy>(all: &[T]) -> Vec<(String, T)> {
    all.iter().map(|t| (name(t), *t)).collect()
}

/// The value called `text` among `all`, or an error naming `what` and listing the names.
pub fn parse<T: Serialize + Copy>(all: &[T], what: &str, text: &str) -> Result<T, String> {
    let items = items(all);
    items
        .iter()
        .find(|(n, _)| n == text)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let names: Vec<&str> = items.iter().map(|(n, _)| n.as_str()).collect();
            format!("{what} \"{text}\" is not one of {}", names.join(", "))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Copy, PartialEq, Serialize)]
    #[serde(rename_all = "kebab-case")]
    enum Pick {
        First,
        #[serde(rename = "the-other")]
        Second,
    }

    #[test]
    fn items_are_serde_names_and_parse_lists_them() {
        assert_eq!(name(&Pick::First), "first");
        let all = [Pick::First, Pick::Second];
        assert_eq!(parse(&all, "pick", "the-other"), Ok(Pick::Second));
        let e = parse(&all, "pick", "third").unwrap_err();
        assert_eq!(e, "pick \"third\" is not one of first, the-other");
    }
}
