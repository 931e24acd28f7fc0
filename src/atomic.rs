//! Atomic file writes: write a temporary file in the target folder, then rename it over the
//! target, so a reader (or a resumed sweep) never sees half a file.

use crate::error::{BimixError, Result};
use std::io::Write;
use std::path::Path;

pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| BimixError::io(dir, e))?;
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(|e| BimixError::io(dir, e))?;
    tmp.write_all(bytes).map_err(|e| BimixError::io(path, e))?;
    tmp.as_file().sync_all().map_err(|e| BimixError::io(path, e))?;
    tmp.persist(path).map_err(|e| BimixError::io(path, e.error))?;
    Ok(())
}

/// Read a text file; a file that is not UTF-8 is refused with the byte offset of the first bad byte.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| BimixError::io(path, e))?;
    String::from_utf8(bytes).map_err(|e| BimixError::Input {
        what: path.display().to_string(),
        detail: format!("is not UTF-8 text: invalid byte 0x{:02x} at byte offset {}", e.as_bytes()[e.utf8_error().valid_up_to()], e.utf8_error().valid_up_to()),
    })
}
