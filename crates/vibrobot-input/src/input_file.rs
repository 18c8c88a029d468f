//! Reading a small input file (a scenario, a schedule): a regular file of at most
//! [`MAX_INPUT_BYTES`], refused otherwise before it is read to the end.

use std::io::Read;
use std::path::Path;

/// The most bytes a scenario or schedule file may hold: 64 KiB. A scenario is a few hundred
/// bytes and a schedule a few kilobytes; anything larger is not one (`/dev/zero`, a log).
pub const MAX_INPUT_BYTES: u64 = 64 * 1024;

/// Why an input file was not read.
#[derive(Debug, thiserror::Error)]
pub enum InputFileError {
    /// It is a directory, a device, a pipe: not a regular file.
    #[error("not a regular file")]
    NotAFile,
    /// It holds more than [`MAX_INPUT_BYTES`].
    #[error(
        "more than {MAX_INPUT_BYTES} bytes (64 KiB); a scenario or schedule file is far smaller"
    )]
    TooLarge,
    /// It could not be opened or read, or is not UTF-8.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// The text of the small input file `path`.
pub fn read_small(path: &Path) -> Result<String, InputFileError> {
    if !std::fs::metadata(path)?.is_file() {
        return Err(InputFileError::NotAFile);
    }
    // Read one byte past the limit, whatever the file's size says: it may grow.
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_INPUT_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(InputFileError::TooLarge);
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scenario_file_without_a_size_limit_was_read_to_the_end() {
        // `simulate --json /dev/zero` grew to 22.9 GiB before it was killed: a device is
        // refused at once, and so is a regular file past the limit.
        assert!(matches!(
            read_small(Path::new("/dev/zero")),
            Err(InputFileError::NotAFile)
        ));
        let dir = std::env::temp_dir().join(format!("vibrobot-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(matches!(read_small(&dir), Err(InputFileError::NotAFile)));
        let big = dir.join("big.toml");
        std::fs::write(&big, "#".repeat(MAX_INPUT_BYTES as usize + 1)).unwrap();
        assert!(matches!(read_small(&big), Err(InputFileError::TooLarge)));
        let ok = dir.join("ok.toml");
        std::fs::write(&ok, "#".repeat(MAX_INPUT_BYTES as usize)).unwrap();
        assert_eq!(read_small(&ok).unwrap().len() as u64, MAX_INPUT_BYTES);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
