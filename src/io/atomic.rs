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
