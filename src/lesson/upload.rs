//! A packing dropped on the lesson's page: its bytes read by the same readers as a file named
//! on the command line, with the same one-line errors (the file name first, then the field).
//!
//! Bounded: at most [`MAX_UPLOAD_BYTES`] are accepted (the server stops reading past it), the
//! name is cut to [`MAX_NAME_CHARS`] characters, and nothing is written to disk.

use crate::scene::{self, Format, Packing, ReadOptions};
use crate::Error;
use std::path::Path;

/// The largest upload (bytes): 8 MiB, five times the 1681-grain scene's 0.16 MB with room for
/// a LAMMPS dump of 20 000 grains.
pub const MAX_UPLOAD_BYTES: usize = 8 << 20;
/// The longest file name kept (characters); the rest is cut.
pub const MAX_NAME_CHARS: usize = 100;

/// The name shown for an upload: its last path component (a browser sends no folder, but a
/// client may), control characters dropped, cut to [`MAX_NAME_CHARS`]; `upload` if empty.
pub fn clean_name(name: &str) -> String {
    let base = name.rsplit(['/', '\\']).next().unwrap_or("");
    let s: String = base
        .chars()
        .filter(|c| !c.is_control())
        .take(MAX_NAME_CHARS)
        .collect();
    if s.trim().is_empty() {
        "upload".into()
    } else {
        s
    }
}

/// Parse an upload named `name` (its extension picks the format, else its content does, as for
/// a file). Errors are the readers' own ([`Error`]), naming `name`.
pub fn read_upload(name: &str, bytes: &[u8]) -> crate::Result<(Packing, Format)> {
    let file = clean_name(name);
    if bytes.len() > MAX_UPLOAD_BYTES {
        return Err(Error::NotText {
            file,
            reason: format!(
                "{} bytes is larger than the {} MiB an upload may have",
                bytes.len(),
                MAX_UPLOAD_BYTES >> 20
            ),
        });
    }
    if let Some(k) = bytes.iter().position(|&b| b == 0) {
        return Err(Error::NotText {
            file,
            reason: format!("not a text file (a NUL byte at byte {k})"),
        });
    }
    let text = std::str::from_utf8(bytes).map_err(|e| Error::NotText {
        file: file.clone(),
        reason: format!(
            "not a text file (invalid UTF-8 at byte {})",
            e.valid_up_to()
        ),
    })?;
    if text.trim().is_empty() {
        return Err(Error::NotText {
            file,
            reason: "the file is empty".into(),
        });
    }
    let format =
        scene::detect_format(Path::new(&file), text).ok_or_else(|| Error::UnknownFormat {
            file: file.clone(),
            reason: "not JSON, not a LAMMPS dump, not columns x y r".into(),
        })?;
    let p = scene::parse(&file, text, format, &ReadOptions::default())?;
    Ok((p, format))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_uploads_give_the_readers_one_line_errors() {
        let e = read_upload("bad.json", br#"{"format": "hyperstat-packing", "#)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("bad.json:") && !e.contains('\n'), "{e}");
        let e = read_upload("x.json", &[b'{', 0]).unwrap_err().to_string();
        assert!(e.contains("NUL"), "{e}");
        let big = vec![b' '; MAX_UPLOAD_BYTES + 1];
        let e = read_upload("big.json", &big).unwrap_err().to_string();
        assert!(e.contains("larger than the 8 MiB"), "{e}");
        let e = read_upload("../../etc/e.txt", b"hello")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("e.txt:"), "{e}");
        let (p, f) = read_upload("hex.json", include_bytes!("../../fixtures/hex.json")).unwrap();
        assert_eq!((p.len(), f), (11, Format::Json));
    }
}
