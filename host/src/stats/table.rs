//! A numeric table read from CSV: a header row of column names, then one row of numbers per
//! line (the layout of blocks × treatments for the Friedman test), parsed by the csv crate.

use std::fmt;
use std::io::Read;

/// Column names and rows of numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

/// What is wrong with a CSV table, and on which line (1-based).
#[derive(Debug)]
pub enum TableError {
    Io(std::io::Error),
    /// A line is not valid UTF-8.
    Utf8 {
        line: usize,
    },
    /// The input has no header line.
    Empty,
    /// A line has an unterminated quoted field.
    Quote {
        line: usize,
    },
    /// A line has the wrong number of fields.
    Width {
        line: usize,
        found: usize,
        expected: usize,
    },
    /// A field is not a finite number.
    Number {
        line: usize,
        column: String,
        field: String,
    },
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "cannot read the table: {e}"),
            Self::Utf8 { line } => write!(f, "line {line}: not valid UTF-8"),
            Self::Empty => write!(
                f,
                "the table is empty: expected a header line of column names"
            ),
            Self::Quote { line } => write!(f, "line {line}: unterminated quoted field"),
            Self::Width {
                line,
                found,
                expected,
            } => write!(f, "line {line}: {found} fields, the header has {expected}"),
            Self::Number {
                line,
                column,
                field,
            } => write!(
                f,
                "line {line}, column `{column}`: `{field}` is not a finite number"
            ),
        }
    }
}

impl std::error::Error for TableError {}

/// Reads a table with the csv crate (RFC 4180 quoting: a quoted field may hold commas, doubled
/// quotes and newlines); fields are trimmed and blank lines are skipped.
pub fn read_table(reader: impl Read) -> Result<Table, TableError> {
    let mut text = Vec::new();
    let mut reader = reader;
    reader.read_to_end(&mut text).map_err(TableError::Io)?;
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_slice());
    let mut columns: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    let mut last_start = None;
    let mut record = csv::StringRecord::new();
    loop {
        let read = csv.read_record(&mut record).map_err(|e| match e.kind() {
            csv::ErrorKind::Utf8 { pos, .. } => TableError::Utf8 {
                line: pos.as_ref().map_or(0, |p| p.line() as usize),
            },
            // With flexible records and no deserialisation, only reading itself can fail.
            _ => TableError::Io(e.into()),
        })?;
        if !read {
            break;
        }
        let position = record
            .position()
            .cloned()
            .unwrap_or_else(csv::Position::new);
        let line = position.line() as usize;
        last_start = Some((line, position.byte() as usize));
        // A line of spaces is one empty field: blank, like an empty line.
        if record.len() == 1 && record[0].is_empty() {
            continue;
        }
        let Some(names) = &columns else {
            columns = Some(record.iter().map(str::to_owned).collect());
            continue;
        };
        if record.len() != names.len() {
            return Err(TableError::Width {
                line,
                found: record.len(),
                expected: names.len(),
            });
        }
        let row = record
            .iter()
            .zip(names)
            .map(|(field, column)| {
                field
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| TableError::Number {
                        line,
                        column: column.clone(),
                        field: field.to_owned(),
                    })
            })
            .collect::<Result<Vec<f64>, _>>()?;
        rows.push(row);
    }
    // An unterminated quote swallows the rest of the input into the last record, which the csv
    // crate accepts; an odd number of quote characters from that record's start reveals it.
    if let Some((line, start)) = last_start {
        if text[start..].iter().filter(|&&b| b == b'"').count() % 2 == 1 {
            return Err(TableError::Quote { line });
        }
    }
    let columns = columns.ok_or(TableError::Empty)?;
    Ok(Table { columns, rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields_keep_commas_and_quotes() {
        let table = read_table("a,\"b, c\",\"say \"\"hi\"\"\"\n1,2,3\n".as_bytes()).unwrap();
        assert_eq!(table.columns, vec!["a", "b, c", r#"say "hi""#]);
        assert!(matches!(
            read_table(r#""open"#.as_bytes()),
            Err(TableError::Quote { line: 1 })
        ));
    }

    #[test]
    fn quoted_newlines_round_trip_through_the_csv_writer() {
        let names = ["plain", "with, comma", "with \"quote\"", "two\nlines"];
        let mut writer = crate::csv_text::CsvText::new(names);
        writer.row(["1", "2.5", "-3", "4e-3"]);
        let table = read_table(writer.into_string().as_bytes()).unwrap();
        assert_eq!(table.columns, names);
        assert_eq!(table.rows, vec![vec![1.0, 2.5, -3.0, 4e-3]]);
    }
}
