//! Tab-separated tables with a header line: the one reader behind the label tables of the data
//! directory and the vocabulary mapper's embedded tables. It parses text (no I/O): callers read
//! the file, name it in their errors, and check the fields they need.

/// A parsed table: the header's fields and the data rows, each with its 1-based line number.
#[derive(Debug, Clone, PartialEq)]
pub struct TsvTable<'a> {
    /// The header's fields, trimmed.
    pub header: Vec<&'a str>,
    /// The data rows in file order.
    pub rows: Vec<TsvRow<'a>>,
}

/// One data row.
#[derive(Debug, Clone, PartialEq)]
pub struct TsvRow<'a> {
    /// 1-based line number in the text.
    pub line: usize,
    /// The row's fields as written (untrimmed: callers decide).
    pub fields: Vec<&'a str>,
}

/// Why a table was rejected, at which line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TsvError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong there.
    pub message: String,
}

impl std::fmt::Display for TsvError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

impl std::error::Error for TsvError {}

impl<'a> TsvTable<'a> {
    /// Parses `text`: `\r\n` line ends are accepted, blank lines skipped, and so are lines
    /// starting with `comment` when one is given; the first remaining line is the header.
    pub fn parse(text: &'a str, comment: Option<&str>) -> Result<Self, TsvError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty() && !comment.is_some_and(|c| l.starts_with(c)));
        let Some((_, header)) = lines.next() else {
            return Err(TsvError { line: 1, message: "missing header".into() });
        };
        let header = header.split('\t').map(str::trim).collect();
        let rows = lines.map(|(line, l)| TsvRow { line, fields: l.split('\t').collect() }).collect();
        Ok(Self { header, rows })
    }

    /// The index of the header column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| *h == name)
    }
}

impl<'a> TsvRow<'a> {
    /// Field `i`, trimmed; empty when the row is shorter (missing trailing fields read as empty).
    pub fn field(&self, i: usize) -> &'a str {
        self.fields.get(i).map_or("", |f| f.trim())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_rows_comments_and_line_numbers() {
        let text = "# comment\r\nname\tvalue \r\n\nsofa\t1\r\n# another\nchair\n";
        let t = TsvTable::parse(text, Some("#")).unwrap();
        assert_eq!(t.header, ["name", "value"]);
        assert_eq!(t.column("value"), Some(1));
        assert_eq!(t.rows.len(), 2);
        assert_eq!((t.rows[0].line, t.rows[0].field(0), t.rows[0].field(1)), (4, "sofa", "1"));
        assert_eq!((t.rows[1].line, t.rows[1].field(1)), (6, ""));
        // Without a comment prefix, `#` lines are data.
        let t = TsvTable::parse(text, None).unwrap();
        assert_eq!(t.header, ["# comment"]);
    }

    #[test]
    fn empty_text_has_no_header() {
        let e = TsvTable::parse("\n\n", None).unwrap_err();
        assert_eq!(e.to_string(), "line 1: missing header");
    }
}
