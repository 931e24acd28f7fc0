//! Atomic file writes: write a temporary file in the target folder, then rename it over the
//! target, so a reader (or a resumed sweep) never sees half a file.

use crate::error::{BimixError, Result};
use std::io::Write;
use std::path::Path;

pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| BimixError::io(dir, e))?;
    // The mode a plain write would give (0666 less the umask; a temporary file is 0600 by default,
    // and the rename keeps it: nobody else could read the results).
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(|e| BimixError::io(dir, e))?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn an_atomic_write_gets_the_mode_of_a_plain_write() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let (plain, atomic) = (dir.path().join("plain.txt"), dir.path().join("atomic.txt"));
        std::fs::write(&plain, b"x").unwrap();
        write_atomic(&atomic, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&atomic), mode(&plain), "atomic {:o}, plain {:o}", mode(&atomic), mode(&plain));
        // Overwriting keeps it so (the rename replaces the file, mode and all).
        write_atomic(&atomic, b"y").unwrap();
        assert_eq!(mode(&atomic), mode(&plain));
    }
}
