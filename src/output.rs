//! Files the tool writes: CSV tables (through the `csv` crate, so fields with commas or quotes
//! are quoted and every row has the header's columns) and atomic text files.

use crate::error::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// Write `text` to `path` atomically: to `path.tmp`, then renamed over `path` (a kill leaves
/// either the old file or the new one, never half of one).
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|source| Error::Write {
            file: path.display().to_string(),
            source,
        })
}

/// A CSV table of `rows` (one serde struct per row: its field names are the header), as text.
pub fn csv_string<S: Serialize>(rows: &[S]) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| Error::BadParam {
            name: "csv",
            reason: e.to_string(),
        })?;
    }
    let bytes = w.into_inner().map_err(|e| Error::BadParam {
        name: "csv",
        reason: e.to_string(),
    })?;
    Ok(String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8"))
}

/// Write a CSV table of `rows` to `path` atomically. With no rows, `header` is written alone.
pub fn write_csv<S: Serialize>(path: &Path, header: &[&str], rows: &[S]) -> Result<()> {
    let text = if rows.is_empty() {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(header).map_err(|e| Error::BadParam {
            name: "csv",
            reason: e.to_string(),
        })?;
        String::from_utf8(w.into_inner().expect("in-memory writer")).expect("UTF-8")
    } else {
        csv_string(rows)?
    };
    write_atomic(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Row {
        scenario: String,
        value: f64,
    }

    /// A field with commas and quotes is quoted: the row keeps its column count.
    #[test]
    fn fields_with_commas_are_quoted() {
        let s = csv_string(&[Row {
            scenario: "ring, G = 5 \"odd\"".into(),
            value: 1.5,
        }])
        .unwrap();
        let mut r = csv::Reader::from_reader(s.as_bytes());
        assert_eq!(r.headers().unwrap().len(), 2);
        let rec = r.records().next().unwrap().unwrap();
        assert_eq!(rec.len(), 2);
        assert_eq!(&rec[0], "ring, G = 5 \"odd\"");
    }
}
