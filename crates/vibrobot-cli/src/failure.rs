//! How a command fails, for the exit code: bad input (2), a run or output that failed (1), a
//! stop by a signal with the work kept (130); and the checks every command shares.

use vibrobot_core::{ParamError, SimError};

/// Refuses an `--out` folder that is an existing file, or below one, before any work (the
/// folder itself is made when the results are written). `what` says what the folder is for.
pub fn check_out_dir(dir: Option<&std::path::Path>, what: &str) -> Result<(), Failure> {
    let Some(d) = dir else { return Ok(()) };
    if d.exists() && !d.is_dir() {
        return Err(Failure::Input(anyhow::anyhow!(
            "`--out {}`: a file of that name exists; --out names a folder for {what}",
            d.display()
        )));
    }
    if let Some(file) = d
        .ancestors()
        .skip(1)
        .take_while(|a| !a.as_os_str().is_empty())
        .find(|a| a.exists() && !a.is_dir())
    {
        return Err(Failure::Input(anyhow::anyhow!(
            "`--out {}`: `{}` is a file, not a folder",
            d.display(),
            file.display()
        )));
    }
    Ok(())
}

/// A failure, classified for the exit code.
pub enum Failure {
    /// Bad input: exit 2.
    Input(anyhow::Error),
    /// The run or the output failed: exit 1.
    Run(anyhow::Error),
    /// Stopped by a signal, work kept: exit 130.
    Interrupted(anyhow::Error),
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Param(p) => Failure::Input(p.into()),
            other => Failure::Run(other.into()),
        }
    }
}

/// A run option that cannot be used, as an input failure.
pub fn bad_option(name: &'static str, value: f64, expected: &str) -> Failure {
    Failure::Input(
        ParamError::BadOption {
            name,
            value,
            expected: expected.to_string(),
        }
        .into(),
    )
}

/// The error and its causes, each cause once: the library errors already name their source in
/// their own message, so a cause whose text is already there is not repeated.
pub fn cause_chain(e: &anyhow::Error) -> String {
    let mut message = e.to_string();
    for cause in e.chain().skip(1) {
        let text = cause.to_string();
        if !message.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
    }
    message
}

/// Bad input: exit code 2.
pub fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

/// A run or the output failed: exit code 1.
pub fn run_err(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Run(e.into())
}
