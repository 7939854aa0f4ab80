//! The two table files a parameter may name: a confusion table (which false label a true
//! object gives rise to) and a size table (box sizes per label).
//!
//! Both are tab-separated with a header line (the core's reader, `#` comments allowed); columns
//! are found by name, others are ignored (a `source` or `note` column may stay). Labels match
//! exactly as written (after trimming); the label `*` is the row used when no other matches.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::Vector3;
use vlnbound_plugin_sdk::core::tsv::TsvTable;

use crate::error::FalsePositivesError;

/// The label of the fallback row of either table.
pub const ANY_LABEL: &str = "*";

/// Largest side a size table may give, metres (a room, not a house).
const MAX_SIDE_M: f64 = 20.0;

/// Labels with weights, drawn by inverse CDF.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedLabels {
    labels: Vec<String>,
    /// Running sums of the weights; the last is the total (> 0).
    cumulative: Vec<f64>,
}

impl WeightedLabels {
    /// The label at `u` in `[0, 1)` of the cumulative weights (a zero weight is never drawn).
    pub fn draw(&self, u: f64) -> &str {
        let total = self.cumulative.last().copied().unwrap_or(0.0);
        let i = self.cumulative.partition_point(|c| *c <= u * total).min(self.labels.len().saturating_sub(1));
        self.labels.get(i).map_or("", String::as_str)
    }

    /// Each label with its probability, in file order.
    pub fn probabilities(&self) -> Vec<(&str, f64)> {
        let total = self.cumulative.last().copied().unwrap_or(1.0);
        let mut previous = 0.0;
        self.labels
            .iter()
            .zip(&self.cumulative)
            .map(|(l, c)| {
                let p = (c - previous) / total;
                previous = *c;
                (l.as_str(), p)
            })
            .collect()
    }
}

/// Rows `true_label -> weights over false labels`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConfusionTable {
    rows: BTreeMap<String, WeightedLabels>,
}

impl ConfusionTable {
    /// Reads and parses the file at `path`.
    pub fn load(path: &Path) -> Result<Self, FalsePositivesError> {
        Self::parse(&read(path)?, path)
    }

    /// Parses `text` (columns `true_label`, `false_label`, `weight`), naming `path` in errors.
    /// A weight is finite and >= 0; every true label has a positive total; a (true, false)
    /// pair appears once.
    pub fn parse(text: &str, path: &Path) -> Result<Self, FalsePositivesError> {
        let (table, header_line) = parse_tsv(text, path)?;
        let [t, f, w] = columns(&table, ["true_label", "false_label", "weight"], path, header_line)?;
        let mut rows: BTreeMap<String, (Vec<String>, Vec<f64>)> = BTreeMap::new();
        for row in &table.rows {
            let err = |detail: String| FalsePositivesError::table(path, row.line, detail);
            let (true_label, false_label) = (row.field(t), row.field(f));
            if true_label.is_empty() || false_label.is_empty() {
                return Err(err("empty label".into()));
            }
            if false_label == ANY_LABEL {
                return Err(err("`*` is not a false label".into()));
            }
            let weight = number(row.field(w))
                .filter(|v| *v >= 0.0)
                .ok_or_else(|| err(format!("weight `{}` is not a finite number >= 0", row.field(w))))?;
            let (labels, weights) = rows.entry(true_label.to_string()).or_default();
            if labels.iter().any(|l| l == false_label) {
                return Err(err(format!("`{true_label}` -> `{false_label}` appears twice")));
            }
            labels.push(false_label.to_string());
            weights.push(weight);
        }
        if rows.is_empty() {
            return Err(FalsePositivesError::table(path, header_line, "no rows"));
        }
        let mut out = BTreeMap::new();
        for (true_label, (labels, weights)) in rows {
            let cumulative: Vec<f64> = weights
                .iter()
                .scan(0.0, |sum, w| {
                    *sum += w;
                    Some(*sum)
                })
                .collect();
            if cumulative.last().is_none_or(|total| *total <= 0.0) {
                return Err(FalsePositivesError::table(
                    path,
                    header_line,
                    format!("`{true_label}` has no positive weight"),
                ));
            }
            out.insert(true_label, WeightedLabels { labels, cumulative });
        }
        Ok(Self { rows: out })
    }

    /// The row of an object: its raw name's, else its category's, else the `*` row.
    pub fn row_for(&self, raw_name: &str, category: &str) -> Option<&WeightedLabels> {
        self.rows.get(raw_name).or_else(|| self.rows.get(category)).or_else(|| self.any_row())
    }

    /// The `*` row, if the table has one.
    pub fn any_row(&self) -> Option<&WeightedLabels> {
        self.rows.get(ANY_LABEL)
    }
}

/// Box sizes (box axes x, y, z; z is the height of an upright box) per label.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SizeTable {
    sizes: BTreeMap<String, Vector3<f64>>,
}

impl SizeTable {
    /// Reads and parses the file at `path`.
    pub fn load(path: &Path) -> Result<Self, FalsePositivesError> {
        Self::parse(&read(path)?, path)
    }

    /// Parses `text` (columns `label`, `size_x_m`, `size_y_m`, `size_z_m`; sides in (0, 20] m,
    /// labels distinct), naming `path` in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, FalsePositivesError> {
        let (table, header_line) = parse_tsv(text, path)?;
        let [l, x, y, z] = columns(&table, ["label", "size_x_m", "size_y_m", "size_z_m"], path, header_line)?;
        let mut sizes = BTreeMap::new();
        for row in &table.rows {
            let err = |detail: String| FalsePositivesError::table(path, row.line, detail);
            let label = row.field(l);
            if label.is_empty() {
                return Err(err("empty label".into()));
            }
            let mut size_m = Vector3::zeros();
            for (i, c) in [x, y, z].into_iter().enumerate() {
                size_m[i] = number(row.field(c)).filter(|v| *v > 0.0 && *v <= MAX_SIDE_M).ok_or_else(|| {
                    err(format!("`{}` = `{}` is not in (0, {MAX_SIDE_M}] m", table.header[c], row.field(c)))
                })?;
            }
            if sizes.insert(label.to_string(), size_m).is_some() {
                return Err(err(format!("label `{label}` appears twice")));
            }
        }
        if sizes.is_empty() {
            return Err(FalsePositivesError::table(path, header_line, "no rows"));
        }
        Ok(Self { sizes })
    }

    /// The size of `label`, else the `*` size.
    pub fn get(&self, label: &str) -> Option<Vector3<f64>> {
        self.sizes.get(label).or_else(|| self.sizes.get(ANY_LABEL)).copied()
    }
}

fn read(path: &Path) -> Result<String, FalsePositivesError> {
    std::fs::read_to_string(path).map_err(|source| FalsePositivesError::Read { path: path.to_path_buf(), source })
}

/// The table and the line number of its header (the first line that is neither blank nor a
/// comment), for errors about the header.
fn parse_tsv<'a>(text: &'a str, path: &Path) -> Result<(TsvTable<'a>, usize), FalsePositivesError> {
    let table = TsvTable::parse(text, Some("#")).map_err(|e| FalsePositivesError::table(path, e.line, e.message))?;
    let header_line = text.lines().position(|l| !l.trim().is_empty() && !l.starts_with('#')).map_or(1, |i| i + 1);
    Ok((table, header_line))
}

fn columns<const N: usize>(
    table: &TsvTable,
    names: [&str; N],
    path: &Path,
    header_line: usize,
) -> Result<[usize; N], FalsePositivesError> {
    let mut out = [0; N];
    for (slot, name) in out.iter_mut().zip(names) {
        *slot = table
            .column(name)
            .ok_or_else(|| FalsePositivesError::table(path, header_line, format!("header has no column `{name}`")))?;
    }
    Ok(out)
}

fn number(field: &str) -> Option<f64> {
    field.parse::<f64>().ok().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path() -> &'static Path {
        Path::new("t.tsv")
    }

    #[test]
    fn confusion_rows_fall_back_from_raw_name_to_category_to_any() {
        let text = "# a comment\ntrue_label\tfalse_label\tweight\tnote\nchair\tstool\t3\tx\nchair\ttable\t1\n\
                    door\twindow\t1\n*\tbox\t1\n";
        let t = ConfusionTable::parse(text, path()).unwrap();
        let chair = t.row_for("chair", "chair").unwrap();
        assert_eq!(chair.probabilities(), [("stool", 0.75), ("table", 0.25)]);
        assert_eq!(
            (chair.draw(0.0), chair.draw(0.74), chair.draw(0.76), chair.draw(0.999_999)),
            ("stool", "stool", "table", "table")
        );
        assert_eq!(t.row_for("sliding door", "door").unwrap().draw(0.5), "window");
        assert_eq!(t.row_for("lamp", "lighting").unwrap().draw(0.5), "box");
        let no_any = ConfusionTable::parse("true_label\tfalse_label\tweight\nchair\tstool\t1\n", path()).unwrap();
        assert!(no_any.row_for("lamp", "lighting").is_none() && no_any.any_row().is_none());
    }

    #[test]
    fn zero_weights_are_never_drawn() {
        let t = ConfusionTable::parse("true_label\tfalse_label\tweight\nchair\tsofa\t0\nchair\tstool\t2\n", path())
            .unwrap();
        let row = t.row_for("chair", "").unwrap();
        assert!((0..100).all(|i| row.draw(f64::from(i) / 100.0) == "stool"));
    }

    #[test]
    fn bad_confusion_tables_name_the_file_and_line() {
        let bad = [
            ("true_label\tfalse\tweight\nchair\tstool\t1\n", "line 1: header has no column `false_label`"),
            ("true_label\tfalse_label\tweight\nchair\tstool\tmany\n", "line 2: weight `many`"),
            ("true_label\tfalse_label\tweight\nchair\tstool\t-1\n", "line 2: weight `-1`"),
            (
                "true_label\tfalse_label\tweight\nchair\tstool\t1\nchair\tstool\t2\n",
                "line 3: `chair` -> `stool` appears twice",
            ),
            ("true_label\tfalse_label\tweight\nchair\t*\t1\n", "line 2: `*` is not a false label"),
            ("true_label\tfalse_label\tweight\nchair\tstool\t0\n", "`chair` has no positive weight"),
            ("true_label\tfalse_label\tweight\n", "no rows"),
            ("\n", "missing header"),
        ];
        for (text, expected) in bad {
            let e = ConfusionTable::parse(text, path()).unwrap_err().to_string();
            assert!(e.starts_with("t.tsv: ") && e.contains(expected), "{e}");
        }
    }

    #[test]
    fn size_tables_parse_and_reject_bad_sides() {
        let t =
            SizeTable::parse("label\tsize_x_m\tsize_y_m\tsize_z_m\nchair\t0.5\t0.5\t0.9\n*\t0.4\t0.4\t0.4\n", path())
                .unwrap();
        assert_eq!(t.get("chair"), Some(Vector3::new(0.5, 0.5, 0.9)));
        assert_eq!(t.get("lamp"), Some(Vector3::repeat(0.4)));
        for (text, expected) in [
            ("label\tsize_x_m\tsize_y_m\nchair\t1\t1\n", "header has no column `size_z_m`"),
            ("label\tsize_x_m\tsize_y_m\tsize_z_m\nchair\t0\t1\t1\n", "line 2: `size_x_m` = `0`"),
            ("label\tsize_x_m\tsize_y_m\tsize_z_m\nchair\t1\t1\t25\n", "line 2: `size_z_m` = `25`"),
            (
                "label\tsize_x_m\tsize_y_m\tsize_z_m\nchair\t1\t1\t1\nchair\t1\t1\t1\n",
                "line 3: label `chair` appears twice",
            ),
        ] {
            let e = SizeTable::parse(text, path()).unwrap_err().to_string();
            assert!(e.contains(expected), "{e}");
        }
        let e = SizeTable::load(Path::new("/nonexistent/sizes.tsv")).unwrap_err().to_string();
        assert!(e.starts_with("/nonexistent/sizes.tsv: cannot read"), "{e}");
    }
}
