//! Tables written twice from one set of values: as a CSV file (full precision)
//! and as a Markdown table in the report (4 significant digits), so the
//! report's figures are the CSV's by construction, and a test can check it.
//!
//! Each Markdown table is preceded by `<!-- table: FILE.csv -->`, naming the
//! CSV it shows: same columns, same rows, same order.

/// One value of a table.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Text(String),
    Int(u64),
    Num(f64),
    /// No value (e.g. no frame had a point inside): empty in the CSV, `-` in the report.
    Empty,
}

impl Cell {
    pub fn text(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }

    /// The CSV spelling: numbers with 7 significant digits; text with a comma
    /// or a quote in double quotes (RFC 4180).
    pub fn csv(&self) -> String {
        match self {
            Cell::Text(s) if s.contains([',', '"', '\n']) => format!("\"{}\"", s.replace('"', "\"\"")),
            Cell::Text(s) => s.clone(),
            Cell::Int(i) => i.to_string(),
            Cell::Num(x) => format!("{x:.6e}"),
            Cell::Empty => String::new(),
        }
    }

    /// The report's spelling: numbers with 4 significant digits.
    pub fn markdown(&self) -> String {
        match self {
            Cell::Text(s) => s.replace('|', "\\|"),
            Cell::Int(i) => i.to_string(),
            Cell::Num(x) => sig4(*x),
            Cell::Empty => "-".into(),
        }
    }
}

/// `x` with 4 significant digits: fixed notation between 0.01 and 1e5, else scientific.
pub fn sig4(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return x.to_string();
    }
    let a = x.abs();
    if (0.01..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// A table with a CSV file name, column names and rows.
#[derive(Debug, Clone)]
pub struct Table {
    /// File name in the output directory, e.g. `exp1_snapshots.csv`.
    pub file: String,
    pub columns: Vec<&'static str>,
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    pub fn new(file: impl Into<String>, columns: &[&'static str]) -> Table {
        Table { file: file.into(), columns: columns.to_vec(), rows: Vec::new() }
    }

    pub fn push(&mut self, row: Vec<Cell>) {
        debug_assert_eq!(row.len(), self.columns.len(), "row width of {}", self.file);
        self.rows.push(row);
    }

    pub fn csv(&self) -> String {
        let mut out = self.columns.join(",");
        out.push('\n');
        for row in &self.rows {
            let cells: Vec<String> = row.iter().map(|c| c.csv()).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }

    /// The Markdown table, headed by the comment naming its CSV.
    pub fn markdown(&self) -> String {
        let mut out = format!("<!-- table: {} -->\n", self.file);
        out.push_str(&format!("| {} |\n", self.columns.join(" | ")));
        out.push_str(&format!("|{}\n", "---|".repeat(self.columns.len())));
        for row in &self.rows {
            let cells: Vec<String> = row.iter().map(|c| c.markdown()).collect();
            out.push_str(&format!("| {} |\n", cells.join(" | ")));
        }
        out.push_str(&format!("\n(data: [`{0}`]({0}))\n", self.file));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig4_keeps_four_significant_digits() {
        assert_eq!(sig4(0.0), "0");
        assert_eq!(sig4(6.4123e-2), "0.06412");
        assert_eq!(sig4(1.6e-4), "1.600e-4");
        assert_eq!(sig4(29.876), "29.88");
        assert_eq!(sig4(13456.2), "13456");
        assert_eq!(sig4(2.5e7), "2.500e7");
    }

    #[test]
    fn markdown_and_csv_show_the_same_rows() {
        let mut t = Table::new("t.csv", &["method", "depth_m", "n"]);
        t.push(vec![Cell::text("reflect"), Cell::Num(0.0123456), Cell::Int(3)]);
        t.push(vec![Cell::text("ray-sphere"), Cell::Num(0.0), Cell::Empty]);
        t.push(vec![Cell::text("a, \"b\""), Cell::Num(-1.5), Cell::Int(0)]);
        assert_eq!(
            t.csv(),
            "method,depth_m,n\nreflect,1.234560e-2,3\nray-sphere,0.000000e0,\n\"a, \"\"b\"\"\",-1.500000e0,0\n"
        );
        let md = t.markdown();
        assert!(md.starts_with("<!-- table: t.csv -->\n| method | depth_m | n |\n|---|---|---|\n"), "{md}");
        assert!(md.contains("| reflect | 0.01235 | 3 |") && md.contains("| ray-sphere | 0 | - |"), "{md}");
    }
}
