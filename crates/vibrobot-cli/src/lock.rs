//! Exclusive use of an output while a command writes it.
//!
//! A command that journals, caches or fills a folder of results holds an exclusive lock of the
//! operating system ([`File::try_lock`]) on a small *lock file* beside what it writes, from
//! before it reads or writes any of it until it is done:
//!
//! | command                | lock file                                                   |
//! |------------------------|-------------------------------------------------------------|
//! | `sweep --out FILE`     | `FILE.lock`, beside `FILE.journal` and `FILE.tmp`           |
//! | `optimize --out DIR`   | `DIR/.vibrobot.lock`                                        |
//! | `reproduce --out DIR`  | `DIR/.vibrobot.lock`                                        |
//! | `control` (its cache)  | `speed-map-KEY.csv.lock`, beside the map and its `.tmp`     |
//!
//! The lock file holds the process id of its holder, in decimal, and a newline, so that a
//! second command can say which process holds the output. The lock itself is the system's, not
//! the file's existence: the system releases it when its holder ends, however it ends (a
//! SIGKILL included), so a lock file left behind by a killed command holds no lock, and the
//! next command takes it over (until it has written its own id there, the file names the killed
//! one: a command refused meanwhile waits past an id of no running process). A holder that ends
//! normally deletes its lock file while it still holds the lock; a command that locks a file
//! which is by then no longer the one at its path (deleted by its holder meanwhile) tries again,
//! so two commands never both hold an output.

use std::fs::File;
use std::io::{ErrorKind, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::anyhow;

use crate::failure::Failure;

/// The lock file of a folder of results (`optimize --out DIR`, `reproduce --out DIR`).
pub const FOLDER_LOCK: &str = ".vibrobot.lock";
/// How long a second command waits for a holder that has just taken the lock to write its
/// process id.
const PID_WAIT: Duration = Duration::from_secs(1);
/// Attempts to lock a file that its holders keep deleting: in practice two at most.
const ATTEMPTS: usize = 100;

/// An output held by this process: released, and its lock file deleted, when dropped.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    /// The locked file; `None` on a file system without locks (nothing is held there).
    file: Option<File>,
}

/// Why an output cannot be locked.
#[derive(Debug)]
pub enum LockError {
    /// Another process holds it.
    Busy(Busy),
    /// The lock file cannot be made, read or locked.
    Io(anyhow::Error),
}

/// An output that another process holds.
#[derive(Debug)]
pub struct Busy {
    /// The holder's process id, when it has written it.
    pub pid: Option<u32>,
    /// The lock file.
    pub lock: PathBuf,
}

impl Busy {
    /// `process N`, or `another process` when the holder has not said who it is.
    pub fn holder(&self) -> String {
        match self.pid {
            Some(pid) => format!("process {pid}"),
            None => "another process".to_string(),
        }
    }
}

impl OutputLock {
    /// Take the lock of the output whose lock file is `path` (its folder must exist), or say
    /// which process holds it. Never waits for a holder.
    pub fn acquire(path: &Path) -> Result<OutputLock, LockError> {
        let io = |e: std::io::Error, what: &str| {
            LockError::Io(
                anyhow::Error::new(e).context(format!("cannot {what} `{}`", path.display())),
            )
        };
        let busy = |pid| {
            LockError::Busy(Busy {
                pid,
                lock: path.to_path_buf(),
            })
        };
        for _ in 0..ATTEMPTS {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(path)
                .map_err(|e| io(e, "create the lock file"))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => match holder(&mut file) {
                    Holder::Running(pid) => return Err(busy(Some(pid))),
                    Holder::Unnamed => return Err(busy(None)),
                    // Ended meanwhile: the lock is this process's now.
                    Holder::Gone => {}
                },
                Err(std::fs::TryLockError::Error(e)) if e.kind() == ErrorKind::Unsupported => {
                    eprintln!(
                        "warning: the file system of `{}` has no file locks: nothing keeps a second command off this output",
                        path.display()
                    );
                    drop(file);
                    let _ = std::fs::remove_file(path);
                    return Ok(OutputLock {
                        path: path.to_path_buf(),
                        file: None,
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(io(e, "lock")),
            }
            // Locked; but if its holder deleted the file meanwhile, the lock is of a file no
            // one else can find: try again with the one at the path now.
            if !still_at(&file, path).map_err(|e| io(e, "read"))? {
                continue;
            }
            file.set_len(0)
                .and_then(|()| file.seek(SeekFrom::Start(0)))
                .and_then(|_| file.write_all(format!("{}\n", std::process::id()).as_bytes()))
                .and_then(|()| file.flush())
                .map_err(|e| io(e, "write"))?;
            return Ok(OutputLock {
                path: path.to_path_buf(),
                file: Some(file),
            });
        }
        Err(LockError::Io(anyhow!(
            "cannot lock `{}`: it is deleted and made again faster than it can be locked",
            path.display()
        )))
    }

    /// [`OutputLock::acquire`] for a command that cannot go on without the output: a held
    /// output is refused (exit code 2) with `what` (the output, as the message names it), `by`
    /// (what the holder is) and `advice` (what to do); so is a lock file that cannot be made
    /// or locked: the output cannot be written there, and nothing has been computed yet.
    pub fn acquire_or_refuse(
        path: &Path,
        what: &str,
        by: &str,
        advice: &str,
    ) -> Result<OutputLock, Failure> {
        OutputLock::acquire(path).map_err(|e| match e {
            LockError::Busy(b) => Failure::Input(anyhow!(
                "{what} is in use by {}, {by} (it holds the lock `{}`): {advice}",
                b.holder(),
                b.lock.display()
            )),
            LockError::Io(e) => Failure::Input(e),
        })
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            // Deleted while still held, then released by closing: see the module's notes.
            let _ = std::fs::remove_file(&self.path);
            drop(file);
        }
    }
}

/// Who holds the lock of a lock file that could not be locked.
enum Holder {
    /// The process of this id.
    Running(u32),
    /// A process that has not written its id in time.
    Unnamed,
    /// No one any more: tried again, the lock was taken, and is this process's.
    Gone,
}

/// Who holds the lock of `file`: waits a little for a holder that has just taken the lock (its
/// id is written right after). Until then the file may still hold the id of a holder that was
/// killed: an id of no running process is not the holder's, and is waited past, the lock tried
/// again meanwhile (its holder may have ended).
fn holder(file: &mut File) -> Holder {
    let start = Instant::now();
    loop {
        let mut text = String::new();
        let read = file
            .seek(SeekFrom::Start(0))
            .and_then(|_| file.read_to_string(&mut text));
        if read.is_ok() {
            let pid = text.strip_suffix('\n').and_then(|t| t.parse().ok());
            if let Some(pid) = pid.filter(|&p| running(p)) {
                return Holder::Running(pid);
            }
        }
        if read.is_err() || start.elapsed() >= PID_WAIT {
            return Holder::Unnamed;
        }
        std::thread::sleep(Duration::from_millis(10));
        if file.try_lock().is_ok() {
            return Holder::Gone;
        }
    }
}

/// Whether process `pid` runs (is neither gone nor a zombie), where `/proc` tells; elsewhere
/// assumed.
fn running(pid: u32) -> bool {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return true;
    }
    // `PID (NAME) STATE ...`
    std::fs::read_to_string(proc.join(pid.to_string()).join("stat")).is_ok_and(|stat| {
        stat.rsplit_once(") ")
            .is_some_and(|(_, rest)| !rest.starts_with(['Z', 'X']))
    })
}

/// Whether `file` is still the file at `path`.
#[cfg(unix)]
fn still_at(file: &File, path: &Path) -> std::io::Result<bool> {
    use std::os::unix::fs::MetadataExt;
    let held = file.metadata()?;
    Ok(match std::fs::metadata(path) {
        Ok(now) => now.dev() == held.dev() && now.ino() == held.ino(),
        Err(e) if e.kind() == ErrorKind::NotFound => false,
        Err(e) => return Err(e),
    })
}

/// Whether `file` is still the file at `path` (elsewhere: whether a file is there).
#[cfg(not(unix))]
fn still_at(_file: &File, path: &Path) -> std::io::Result<bool> {
    Ok(path.exists())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_output_is_refused_with_its_holder_and_free_once_released() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv.lock");
        let held = OutputLock::acquire(&path).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{}\n", std::process::id())
        );
        // A second open file is locked out as a second process is.
        match OutputLock::acquire(&path) {
            Err(LockError::Busy(b)) => {
                assert_eq!(b.pid, Some(std::process::id()));
                assert_eq!(b.holder(), format!("process {}", std::process::id()));
            }
            other => panic!("{other:?}"),
        }
        let refused =
            OutputLock::acquire_or_refuse(&path, "`out.csv`", "a test", "wait for it").unwrap_err();
        let Failure::Input(e) = refused else {
            panic!("not an input failure")
        };
        assert!(
            e.to_string().starts_with(&format!(
                "`out.csv` is in use by process {}",
                std::process::id()
            )),
            "{e}"
        );
        drop(held);
        assert!(!path.exists());
        let again = OutputLock::acquire(&path).unwrap();
        drop(again);
    }

    #[test]
    fn a_lock_file_left_by_a_dead_holder_is_taken_over() {
        // What a killed holder leaves: its file, with no lock on it (the system released it).
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(".vibrobot.lock");
        std::fs::write(&path, "4194303\n").unwrap();
        let held = OutputLock::acquire(&path).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{}\n", std::process::id())
        );
        drop(held);
    }

    #[test]
    fn a_holder_that_ends_before_writing_its_id_leaves_the_lock_to_the_next() {
        // A new holder of a killed one's lock file, which ends before it writes its own id: the
        // dead id is not reported, and the lock, free again, is taken.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv.lock");
        std::fs::write(&path, "4194303\n").unwrap();
        let new_holder = File::options().read(true).write(true).open(&path).unwrap();
        new_holder.lock().unwrap();
        let ends = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            drop(new_holder);
        });
        let held = OutputLock::acquire(&path).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{}\n", std::process::id())
        );
        ends.join().unwrap();
        drop(held);
    }

    #[test]
    fn a_holder_that_has_not_written_its_id_is_another_process() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.lock");
        let f = File::create(&path).unwrap();
        f.lock().unwrap();
        match OutputLock::acquire(&path) {
            Err(LockError::Busy(b)) => assert_eq!(b.holder(), "another process"),
            other => panic!("{other:?}"),
        }
    }
}
