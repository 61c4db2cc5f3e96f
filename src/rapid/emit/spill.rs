//! The skill PROCs of a large module kept out of memory while the rest is written: RAPID
//! wants every declaration before the first routine, and the declarations are complete
//! only once the last PROC has been written, so the PROC text (four fifths of a large
//! module) waits in an anonymous temporary file until the head is out, instead of in the
//! heap. The file is deleted when it is closed, also when emission fails.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};

/// Bytes copied per read when the spilled text goes to its destination.
const COPY_BUFFER: usize = 1 << 20;

/// The temporary file the PROC text goes to, and what went into it.
#[derive(Debug)]
pub struct Spill {
    file: File,
    len: u64,
    /// The first write that failed; everything after it is lost, so the emission fails.
    error: Option<std::io::Error>,
}

impl Spill {
    /// A new anonymous temporary file (in `TMPDIR`).
    pub fn new() -> std::io::Result<Spill> {
        Ok(Spill { file: tempfile::tempfile().map_err(located)?, len: 0, error: None })
    }

    /// Appends `text`; a failure is kept for [`Spill::copy_to`] to report.
    pub fn push(&mut self, text: &str) {
        if self.error.is_some() {
            return;
        }
        match self.file.write_all(text.as_bytes()) {
            Ok(()) => self.len += text.len() as u64,
            Err(e) => self.error = Some(located(e)),
        }
    }

    /// Bytes spilled so far.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Forgets everything spilled (the parallel pass fell back to one thread, which keeps
    /// its text in memory).
    pub fn clear(&mut self) {
        self.len = 0;
        if let Err(e) = self.file.set_len(0).and_then(|()| self.file.seek(SeekFrom::Start(0)).map(|_| ())) {
            self.error.get_or_insert(e);
        }
    }

    /// Writes the spilled text into `out`, in the order it was spilled.
    pub fn copy_to(mut self, out: &mut dyn Write) -> std::io::Result<()> {
        if let Some(e) = self.error {
            return Err(e);
        }
        self.file.seek(SeekFrom::Start(0)).map_err(located)?;
        let mut buf = vec![0u8; COPY_BUFFER];
        let mut left = self.len;
        while left > 0 {
            let want = usize::try_from(left).map_or(COPY_BUFFER, |l| l.min(COPY_BUFFER));
            let n = self.file.read(buf.get_mut(..want).unwrap_or(&mut [])).map_err(located)?;
            if n == 0 {
                return Err(std::io::Error::new(std::io::ErrorKind::UnexpectedEof, "the spilled module text is shorter than written"));
            }
            out.write_all(buf.get(..n).unwrap_or(&[]))?;
            left -= n as u64;
        }
        Ok(())
    }
}

/// `e` saying that it concerns the temporary file, and where that is: a full `TMPDIR` must
/// not read as a problem with the output file.
fn located(e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("the temporary file for the skill PROCs in {}: {e}", std::env::temp_dir().display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spilled_text_comes_back_in_order_and_clear_forgets_it() {
        let mut s = Spill::new().expect("a temporary file");
        s.push("first\n");
        s.clear();
        s.push("MODULE a\n");
        s.push(&"x".repeat(3 * COPY_BUFFER + 7));
        s.push("ENDMODULE\n");
        assert_eq!(s.len(), (9 + 3 * COPY_BUFFER + 7 + 10) as u64);
        let mut out = Vec::new();
        s.copy_to(&mut out).expect("copied");
        let expected = format!("MODULE a\n{}ENDMODULE\n", "x".repeat(3 * COPY_BUFFER + 7));
        assert!(out == expected.as_bytes(), "the text read back differs from the text spilled");
    }

    #[test]
    fn a_spill_error_names_the_temporary_file() {
        let e = located(std::io::Error::new(std::io::ErrorKind::StorageFull, "no space left on device"));
        assert_eq!(e.kind(), std::io::ErrorKind::StorageFull);
        let text = e.to_string();
        assert!(text.starts_with("the temporary file for the skill PROCs in ") && text.ends_with(": no space left on device"), "{text}");
    }
}
