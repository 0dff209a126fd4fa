//! CSV text built row by row with the csv crate, for the files the host writes: a field is quoted
//! when it holds a comma, a quote or a line break, so machine strings and paths round-trip.

/// An in-memory CSV document: a header row, then rows of the same width.
pub struct CsvText {
    writer: csv::Writer<Vec<u8>>,
}

impl CsvText {
    /// A document whose first row is `header`.
    pub fn new<I, F>(header: I) -> Self
    where
        I: IntoIterator<Item = F>,
        F: AsRef<str>,
    {
        let mut text = Self {
            writer: csv::WriterBuilder::new()
                .flexible(false)
                .from_writer(Vec::new()),
        };
        text.row(header);
        text
    }

    /// Appends one row. Rows must have the header's width.
    ///
    /// # Panics
    /// If the row's width differs from the header's: a programming error of the caller.
    pub fn row<I, F>(&mut self, fields: I)
    where
        I: IntoIterator<Item = F>,
        F: AsRef<str>,
    {
        // Writing into memory cannot fail; only a width mismatch can.
        for field in fields {
            self.writer
                .write_field(field.as_ref())
                .expect("a CSV row has the header's width");
        }
        self.writer
            .write_record(None::<&[u8]>)
            .expect("a CSV row has the header's width");
    }

    /// The document as text.
    pub fn into_string(self) -> String {
        let bytes = self
            .writer
            .into_inner()
            .unwrap_or_else(|_| unreachable!("flushing into memory cannot fail"));
        // Every field was a `str`.
        String::from_utf8(bytes).unwrap_or_else(|_| unreachable!("CSV of UTF-8 fields is UTF-8"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_needing_quotes_are_quoted_and_round_trip() {
        let tricky = ["plain", "a,b", "say \"hi\"", "two\nlines", ""];
        let mut text = CsvText::new(["field"; 5]);
        text.row(tricky);
        let text = text.into_string();
        assert_eq!(
            text,
            "field,field,field,field,field\nplain,\"a,b\",\"say \"\"hi\"\"\",\"two\nlines\",\n"
        );
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].iter().collect::<Vec<_>>(), tricky);
    }
}
