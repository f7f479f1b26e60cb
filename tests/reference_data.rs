//! The authors' reference data (`tests/reference/authors-2d`, a copy of their code's outputs):
//! a CSV file as a table of named columns.

use std::collections::HashMap;
use std::path::PathBuf;

/// The directory of the authors' reference data.
pub fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reference/authors-2d")
}

/// A CSV file: a header and rows of text cells.
pub struct Table {
    columns: HashMap<String, usize>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// Rows (the header not counted).
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// The cell of `column` in `row`, as text.
    pub fn text(&self, row: usize, column: &str) -> &str {
        let c = self.columns[column];
        &self.rows[row][c]
    }

    /// The cell of `column` in `row` as a number ("NaN" reads as NaN).
    pub fn get(&self, row: usize, column: &str) -> f64 {
        let text = self.text(row, column);
        text.parse()
            .unwrap_or_else(|e| panic!("{column} = {text:?} in row {row}: {e}"))
    }
}

/// Reads `name` (relative to [`dir`]).
pub fn table(name: &str) -> Table {
    read(&dir().join(name))
}

/// Reads the CSV file at `path`.
pub fn read(path: &std::path::Path) -> Table {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let columns = r
        .headers()
        .expect("a header")
        .iter()
        .enumerate()
        .map(|(i, h)| (h.to_owned(), i))
        .collect();
    let rows = r
        .records()
        .map(|rec| rec.expect("a record").iter().map(str::to_owned).collect())
        .collect();
    Table { columns, rows }
}
