//! Interruption: `sweep`, `optimize` and `control` stopped at pseudo-random points, by SIGKILL,
//! SIGINT or SIGTERM, several times in a row, end once run again with the files an
//! uninterrupted run writes, byte for byte; and two processes started together on one output
//! never corrupt it: one is refused, naming the other, or they run one after the other.
//!
//! What each command keeps across an interruption (README.md, `src/signals.rs`):
//!
//! - `sweep --out FILE` journals its finished points in `FILE.journal`; the same command with
//!   `--resume` computes the others and writes `FILE` through `FILE.tmp` and a rename. SIGINT and
//!   SIGTERM stop it after the points in flight with exit code 130; one that comes before its
//!   handler is installed (before any point is computed), and SIGKILL, end it at once.
//! - `optimize --out DIR` has no journal: it is run again from the start, deterministic for its
//!   seed. SIGINT and SIGTERM end it with the best point so far, exit code 130, and a
//!   `history.csv` that is the beginning of the whole search's.
//! - `control` caches its speed map once computed (written whole, through a rename); it has no
//!   signal handler, so every signal ends it at once.
//! - `reproduce --out DIR` has no journal either, and no signal handler: killed, it is run
//!   again from the start (one short chain: it takes seconds a run).
//!
//! The kill points come from a fixed-seed generator written here (`VIBROBOT_INTERRUPTION_SEED`
//! replaces the seed): a few milliseconds after the start (before the first row), once a
//! sweep's journal holds a drawn number of rows (robust to the machine's load: the row count,
//! not the clock, says how far it is), once the result's or the map's temporary file appears
//! (the last moments), after a drawn fraction of an uninterrupted run's wall time (the commands
//! without a journal), or after the command ended by itself (counted: the signal then reaches
//! no one). Every failure message lists the steps that led to it, seed included.
//!
//! The ignored `long_*` tests run more chains (`VIBROBOT_INTERRUPTION_CHAINS`, default 20) on
//! bigger studies; `--nocapture` prints the tallies of every test.
#![cfg(unix)]

mod common;

use std::collections::BTreeMap;
use std::io::Read as _;
use std::os::unix::process::ExitStatusExt as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Output};
use std::time::{Duration, Instant};

use common::{start, vibrobot};

// ---------------------------------------------------------------------------------------------
// The generator, the signals, and one interrupted process.

/// SplitMix64: the same sequence on every run and machine.
struct Rng(u64);

impl Rng {
    fn new(default_seed: u64) -> Rng {
        let seed = std::env::var("VIBROBOT_INTERRUPTION_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(default_seed);
        Rng(seed)
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n`, `n > 0` (the modulo's bias is below 1e-12 for the `n` used here).
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn signal(&mut self) -> Signal {
        Signal::ALL[self.below(3) as usize]
    }
}

/// Chains of the long tests: `VIBROBOT_INTERRUPTION_CHAINS`, else 20.
fn long_chains() -> usize {
    std::env::var("VIBROBOT_INTERRUPTION_CHAINS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20)
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Signal {
    Kill,
    Int,
    Term,
}

impl Signal {
    const ALL: [Signal; 3] = [Signal::Kill, Signal::Int, Signal::Term];

    fn number(self) -> i32 {
        match self {
            Signal::Kill => libc::SIGKILL,
            Signal::Int => libc::SIGINT,
            Signal::Term => libc::SIGTERM,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Signal::Kill => "SIGKILL",
            Signal::Int => "SIGINT",
            Signal::Term => "SIGTERM",
        }
    }
}

/// Send `signal` to `child`, which has not been waited for: its id is still its own, even if it
/// has exited.
fn send(child: &Child, signal: Signal) {
    // SAFETY: kill(2) takes plain integers; the id is of an unreaped child of this process.
    let r = unsafe { libc::kill(child.id() as libc::pid_t, signal.number()) };
    assert_eq!(r, 0, "kill({}, {})", child.id(), signal.name());
}

/// Block until `child` has exited, without reaping it.
fn wait_unreaped(child: &Child) {
    loop {
        // SAFETY: waitid(2) fills the zeroed siginfo_t it is given, and WNOWAIT leaves the child
        // to be reaped by `Child::wait`.
        let r = unsafe {
            let mut info: libc::siginfo_t = std::mem::zeroed();
            libc::waitid(
                libc::P_PID,
                child.id() as libc::id_t,
                &mut info,
                libc::WEXITED | libc::WNOWAIT,
            )
        };
        if r == 0 {
            return;
        }
        let e = std::io::Error::last_os_error();
        assert_eq!(e.kind(), std::io::ErrorKind::Interrupted, "waitid: {e}");
    }
}

/// Poll `ready` every `pause` until it holds (true: `child` is unreaped, so a signal is still
/// its own) or `child` has ended (false: reaped).
fn until(child: &mut Child, mut ready: impl FnMut() -> bool, pause: Duration) -> bool {
    let begun = Instant::now();
    loop {
        if ready() {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        assert!(
            begun.elapsed() < Duration::from_secs(120),
            "process {} neither reached its kill point nor ended in 120 s",
            child.id()
        );
        if pause.is_zero() {
            std::thread::yield_now();
        } else {
            std::thread::sleep(pause);
        }
    }
}

/// When a process is sent its signal.
#[derive(Clone, Copy, Debug)]
enum When {
    /// This many microseconds after its start: before, while or just after it takes its output.
    Start(u64),
    /// Once the sweep's journal holds this many rows.
    Rows(u64),
    /// Once the temporary file of its result or cached map is there: its last moments.
    Writing,
    /// This many microseconds after its start, a fraction of an uninterrupted run's time.
    Timed(u64),
    /// Once it has exited by itself: the signal then reaches no one.
    Exited,
}

impl When {
    fn stage(self) -> &'static str {
        match self {
            When::Start(_) => "start",
            When::Rows(_) => "rows",
            When::Writing => "writing",
            When::Timed(_) => "timed",
            When::Exited => "after exit",
        }
    }
}

/// One process sent a signal, and what it did.
struct Run {
    signal: Signal,
    when: When,
    pid: u32,
    out: Output,
}

impl Run {
    fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.out.stderr).into_owned()
    }
}

/// The rows of a growing journal, read as they are appended: its complete lines past its two
/// of head.
struct Rows {
    path: PathBuf,
    file: Option<std::fs::File>,
    lines: u64,
    buf: Vec<u8>,
}

impl Rows {
    fn new(path: &Path) -> Rows {
        Rows {
            path: path.to_path_buf(),
            file: None,
            lines: 0,
            buf: vec![0; 1 << 16],
        }
    }

    fn now(&mut self) -> u64 {
        if self.file.is_none() {
            self.file = std::fs::File::open(&self.path).ok();
        }
        if let Some(f) = &mut self.file {
            while let Ok(n @ 1..) = f.read(&mut self.buf) {
                self.lines += self.buf[..n].iter().filter(|&&b| b == b'\n').count() as u64;
            }
        }
        self.lines.saturating_sub(2)
    }
}

/// The rows a resume keeps of the journal at `path`: its complete lines past its head.
fn kept_rows(path: &Path) -> u64 {
    std::fs::read(path).map_or(0, |t| {
        (t.iter().filter(|&&b| b == b'\n').count() as u64).saturating_sub(2)
    })
}

/// Start `vibrobot ARGS` in `dir` and send it `signal` at `when`: `journal` is the sweep's, for
/// [`When::Rows`], and `writing` says whether its temporary file is there, for
/// [`When::Writing`].
fn run_and_signal(
    dir: &Path,
    args: &[String],
    signal: Signal,
    when: When,
    journal: Option<&Path>,
    writing: &mut dyn FnMut() -> bool,
) -> Run {
    let mut child = spawn(dir, args);
    let alive = match when {
        When::Start(us) | When::Timed(us) => {
            std::thread::sleep(Duration::from_micros(us));
            child.try_wait().unwrap().is_none()
        }
        When::Rows(n) => {
            let mut rows = Rows::new(journal.expect("a sweep's journal"));
            until(&mut child, || rows.now() >= n, Duration::from_millis(1))
        }
        // Polled without a pause: the temporary file of a cached map lives for microseconds.
        When::Writing => until(&mut child, writing, Duration::ZERO),
        When::Exited => {
            wait_unreaped(&child);
            true
        }
    };
    if alive {
        send(&child, signal);
    }
    let pid = child.id();
    Run {
        signal,
        when,
        pid,
        out: child.wait_with_output().unwrap(),
    }
}

/// How a process sent a signal ended.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Ended {
    /// Exit code 0: it finished before the signal, or the signal came after its last point.
    Finished,
    /// Exit code 130: stopped on request, its work kept.
    Interrupted,
    /// Ended by the signal itself.
    Killed,
}

impl Ended {
    fn name(self) -> &'static str {
        match self {
            Ended::Finished => "finished",
            Ended::Interrupted => "exit 130",
            Ended::Killed => "killed",
        }
    }
}

/// How `run` ended, if that is an ending its command documents: 0, 130 for SIGINT and SIGTERM
/// where the command `handles` them, or death by the signal sent.
fn ended(run: &Run, handles: bool) -> Option<Ended> {
    let status = run.out.status;
    match (status.code(), status.signal()) {
        (Some(0), _) => Some(Ended::Finished),
        (Some(130), _) if handles && run.signal != Signal::Kill => Some(Ended::Interrupted),
        (None, Some(s)) if s == run.signal.number() => Some(Ended::Killed),
        _ => None,
    }
}

// ---------------------------------------------------------------------------------------------
// What the tests record: the steps that reproduce a failure, and the figures.

/// The steps a test took, listed by its failure messages: they reproduce it.
struct Log(Vec<String>);

impl Log {
    fn new(test: &str, rng: &Rng) -> Log {
        Log(vec![format!("{test}, seed {}", rng.0)])
    }

    fn note(&mut self, line: String) {
        self.0.push(line);
    }

    fn fail(&self, what: &str) -> ! {
        panic!(
            "{what}\n-- the steps that led to it:\n{}",
            self.0.join("\n")
        )
    }
}

macro_rules! ensure {
    ($log:expr, $cond:expr, $($what:tt)+) => {
        if !$cond {
            $log.fail(&format!($($what)+))
        }
    };
}

/// What a test did, for RELIABILITY.md.
#[derive(Default)]
struct Tally {
    chains: usize,
    signals: BTreeMap<&'static str, usize>,
    stages: BTreeMap<&'static str, usize>,
    ended: BTreeMap<&'static str, usize>,
    pairs: BTreeMap<&'static str, usize>,
}

impl Tally {
    fn add(&mut self, run: &Run, ended: Ended) {
        *self.signals.entry(run.signal.name()).or_default() += 1;
        *self.stages.entry(run.when.stage()).or_default() += 1;
        *self.ended.entry(ended.name()).or_default() += 1;
    }

    fn report(&self, test: &str, begun: Instant) {
        let list = |m: &BTreeMap<&str, usize>| {
            m.iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let n: usize = self.signals.values().sum();
        let mut s = format!("{test}: {:.1} s", begun.elapsed().as_secs_f64());
        if n > 0 {
            s.push_str(&format!(
                "; {} chains, {n} interruptions ({}); kill points: {}; ended: {}",
                self.chains,
                list(&self.signals),
                list(&self.stages),
                list(&self.ended)
            ));
        }
        if !self.pairs.is_empty() {
            s.push_str(&format!("; pairs: {}", list(&self.pairs)));
        }
        eprintln!("{s}");
    }
}

// ---------------------------------------------------------------------------------------------
// Files.

/// The names of the files in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// `dir` holds exactly the files of `reference` (and its folders, theirs), byte for byte.
fn same_files(log: &Log, reference: &Path, dir: &Path) {
    let (want, got) = (listing(reference), listing(dir));
    ensure!(
        log,
        want == got,
        "`{}` holds {got:?}, the uninterrupted run's folder {want:?}",
        dir.display()
    );
    for name in want {
        let (r, d) = (reference.join(&name), dir.join(&name));
        if r.is_dir() {
            same_files(log, &r, &d);
        } else {
            ensure!(
                log,
                std::fs::read(&r).unwrap() == std::fs::read(&d).unwrap(),
                "`{name}` differs from the uninterrupted run's"
            );
        }
    }
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// [`start`] with owned arguments.
fn spawn(dir: &Path, args: &[String]) -> Child {
    start(dir, &args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// `vibrobot ARGS` in `dir`, to its end.
fn run_in(dir: &Path, args: &[String]) -> Output {
    vibrobot().current_dir(dir).args(args).output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// How two processes on one output ended, `(id, output)` each: both in turn (0 and 0), or one
/// refused (exit code 2) naming the other, which finished. Anything else fails.
fn judge_pair(log: &Log, (pa, a): (u32, &Output), (pb, b): (u32, &Output)) -> &'static str {
    for o in [a, b] {
        ensure!(
            log,
            !text(&o.stderr).contains("panicked"),
            "a panic: {}",
            text(&o.stderr)
        );
    }
    let refused_by = |o: &Output, holder: u32| {
        o.status.code() == Some(2)
            && text(&o.stderr).contains(&format!("in use by process {holder}"))
    };
    match (a.status.success(), b.status.success()) {
        (true, true) => "both ran",
        (true, false) if refused_by(b, pa) => "second refused",
        (false, true) if refused_by(a, pb) => "first refused",
        _ => log.fail(&format!(
            "two processes on one output: the first ({pa}) {}: {}\nthe second ({pb}) {}: {}",
            a.status,
            text(&a.stderr),
            b.status,
            text(&b.stderr)
        )),
    }
}

/// Start the second of a pair after a pseudo-random offset from the first's start: at once,
/// within 30 ms, after a drawn fraction of `secs` (an uninterrupted run's time), or once the
/// first has ended.
fn offset(rng: &mut Rng, first: &mut Child, secs: f64, log: &mut Log) {
    match rng.below(4) {
        0 => log.note("  the second at once".into()),
        1 => {
            let us = rng.below(30_000);
            log.note(format!("  the second {us} µs later"));
            std::thread::sleep(Duration::from_micros(us));
        }
        2 => {
            let us = (rng.unit() * secs * 1e6) as u64;
            log.note(format!("  the second {us} µs later"));
            std::thread::sleep(Duration::from_micros(us));
        }
        _ => {
            log.note("  the second once the first has ended".into());
            wait_unreaped(first);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Sweeps.

/// A sweep: its grid and simulated time, its result's name, its number of points.
struct Sweep {
    grid: &'static [&'static str],
    t_end: &'static str,
    out: &'static str,
}

impl Sweep {
    fn points(&self) -> u64 {
        self.grid
            .iter()
            .map(|g| g.rsplit(':').next().unwrap().parse::<u64>().unwrap())
            .product()
    }

    fn args(&self, threads: u64, resume: bool) -> Vec<String> {
        let mut a = strings(&["sweep", "--t-end", self.t_end, "--out", self.out]);
        for g in self.grid {
            a.extend(strings(&["--grid", g]));
        }
        a.extend(strings(&["--threads", &threads.to_string()]));
        if resume {
            a.push("--resume".into());
        }
        a
    }

    /// A folder holding the result of an uninterrupted run, and that run's wall time.
    fn reference(&self) -> (tempfile::TempDir, f64) {
        let dir = tempfile::tempdir().unwrap();
        let begun = Instant::now();
        let out = run_in(dir.path(), &self.args(2, false));
        let secs = begun.elapsed().as_secs_f64();
        assert!(out.status.success(), "{}", text(&out.stderr));
        assert_eq!(listing(dir.path()), [self.out]);
        (dir, secs)
    }
}

/// A grid of 2,400 points of 1 s: about 0.1–0.3 s on one thread.
const SWEEP_CSV: Sweep = Sweep {
    grid: &["omega=10:60:40", "F=50:300:60"],
    t_end: "1",
    out: "map.csv",
};

const SWEEP_PARQUET: Sweep = Sweep {
    grid: &["F=50:300:60", "omega=10:60:40"],
    t_end: "1",
    out: "map.parquet",
};

/// A sweep of `case` interrupted `steps` times in a row, each process but the first with
/// `--resume`, then finished: the folder must hold the uninterrupted result alone. After each
/// interruption the result is absent or already the uninterrupted one (it is written whole,
/// through a rename), a SIGINT or SIGTERM that exits 130 says how many points its journal keeps,
/// and the next process resumes exactly those.
fn sweep_chain(
    rng: &mut Rng,
    case: &Sweep,
    reference: &Path,
    steps: usize,
    tally: &mut Tally,
    log: &mut Log,
) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let points = case.points();
    let result = d.join(case.out);
    let journal = d.join(format!("{}.journal", case.out));
    let tmp = d.join(format!("{}.tmp", case.out));
    let uninterrupted = std::fs::read(reference.join(case.out)).unwrap();
    for step in 0..steps {
        let kept = kept_rows(&journal);
        let signal = rng.signal();
        let r = rng.below(20);
        let when = if r < 3 {
            When::Start(rng.below(20_000))
        } else if r < 16 && kept < points {
            When::Rows(kept + 1 + rng.below(points - kept))
        } else if r < 19 {
            When::Writing
        } else {
            When::Exited
        };
        let threads = 1 + rng.below(2);
        let args = case.args(threads, step > 0);
        log.note(format!(
            "step {step}: `{}` with {kept} rows journaled, {} at {when:?}",
            args.join(" "),
            signal.name()
        ));
        let mut rows = Rows::new(&journal);
        let mut writing = || tmp.exists() || rows.now() >= points;
        let run = run_and_signal(d, &args, signal, when, Some(&journal), &mut writing);
        let stderr = run.stderr();
        log.note(format!(
            "  process {}, {}: {}",
            run.pid,
            run.out.status,
            stderr.trim()
        ));
        ensure!(log, !stderr.contains("panicked"), "a panic");
        let Some(how) = ended(&run, true) else {
            log.fail("an exit status the sweep does not document")
        };
        let after = kept_rows(&journal);
        match how {
            Ended::Killed if signal != Signal::Kill => ensure!(
                log,
                after == kept,
                "killed by {} (before its handler was installed), yet it journaled {} rows",
                signal.name(),
                after - kept
            ),
            Ended::Interrupted => ensure!(
                log,
                stderr.contains(&format!("interrupted: {after} of {points} points are in"))
                    && stderr.contains("--resume"),
                "the journal holds {after} rows"
            ),
            Ended::Finished => ensure!(
                log,
                !journal.exists() && result.exists(),
                "finished, but its journal is left or its result missing"
            ),
            Ended::Killed => {}
        }
        if stderr.contains("resuming: ") {
            ensure!(
                log,
                stderr.contains(&format!("resuming: {kept} of {points} points")),
                "resumed other than the {kept} rows journaled"
            );
        }
        if result.exists() {
            ensure!(
                log,
                std::fs::read(&result).unwrap() == uninterrupted,
                "`{}` is there and is not the uninterrupted result",
                case.out
            );
        }
        tally.add(&run, how);
    }
    let kept = kept_rows(&journal);
    let args = case.args(2, true);
    log.note(format!(
        "finish: `{}` with {kept} rows journaled",
        args.join(" ")
    ));
    let out = run_in(d, &args);
    let stderr = text(&out.stderr);
    ensure!(
        log,
        out.status.success(),
        "the finishing run failed: {stderr}"
    );
    if kept > 0 {
        ensure!(
            log,
            stderr.contains(&format!("resuming: {kept} of {points} points")),
            "the finishing run resumed other than the {kept} rows journaled: {stderr}"
        );
    }
    same_files(log, reference, d);
    tally.chains += 1;
}

/// Two sweeps started together on one `--out`, `rounds` times: from nothing (the second with
/// `--resume` or not), or from a killed sweep's journal (both with `--resume`), the second after a
/// pseudo-random offset. One is refused naming the other, or both run in turn; either way the
/// folder ends with the uninterrupted result alone: no journal, lock or temporary file.
fn sweep_pairs(
    rng: &mut Rng,
    case: &Sweep,
    reference: (&Path, f64),
    rounds: usize,
    tally: &mut Tally,
    log: &mut Log,
) {
    let points = case.points();
    for round in 0..rounds {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let journal = d.join(format!("{}.journal", case.out));
        let interrupted = rng.below(2) == 0;
        if interrupted {
            let when = When::Rows(1 + rng.below(points / 2));
            log.note(format!("pair {round}: first a sweep killed at {when:?}"));
            let args = case.args(1, false);
            let run = run_and_signal(d, &args, Signal::Kill, when, Some(&journal), &mut || false);
            ensure!(log, ended(&run, true).is_some(), "{}", run.out.status);
        }
        let first = case.args(1 + rng.below(2), interrupted);
        let second = case.args(1 + rng.below(2), interrupted || rng.below(2) == 0);
        log.note(format!(
            "pair {round}: `{}` and `{}`",
            first.join(" "),
            second.join(" ")
        ));
        let mut a = spawn(d, &first);
        offset(rng, &mut a, reference.1, log);
        let b = spawn(d, &second);
        let (pa, pb) = (a.id(), b.id());
        let (oa, ob) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let how = judge_pair(log, (pa, &oa), (pb, &ob));
        log.note(format!("  {how}"));
        same_files(log, reference.0, d);
        *tally.pairs.entry(how).or_default() += 1;
    }
}

/// Run `body` with a generator of `seed`, a log named `name` (the test's) and a tally, then
/// print the tally under `label` with the time taken.
fn tallied(name: &str, seed: u64, label: &str, body: impl FnOnce(&mut Rng, &mut Tally, &mut Log)) {
    let begun = Instant::now();
    let mut rng = Rng::new(seed);
    let mut log = Log::new(name, &rng);
    let mut tally = Tally::default();
    body(&mut rng, &mut tally, &mut log);
    tally.report(label, begun);
}

/// Sweeps into CSV and Parquet, three chains each of five interruptions in a row by
/// pseudo-random signals at pseudo-random points (before the first row, at a drawn row count,
/// while the result is written, after the end), each process on one or two threads, resume to
/// the uninterrupted files byte for byte (see [`sweep_chain`]).
#[test]
fn interrupted_sweeps_resume_to_the_uninterrupted_files() {
    tallied(
        "interrupted_sweeps_resume_to_the_uninterrupted_files",
        0x5eed_0001,
        "sweep chains",
        |rng, tally, log| {
            for case in [&SWEEP_CSV, &SWEEP_PARQUET] {
                let (reference, _) = case.reference();
                for _ in 0..3 {
                    sweep_chain(rng, case, reference.path(), 5, tally, log);
                }
            }
        },
    );
}

/// Two sweeps on one output never corrupt it (see [`sweep_pairs`]).
#[test]
fn two_sweeps_on_one_output_never_corrupt_it() {
    tallied(
        "two_sweeps_on_one_output_never_corrupt_it",
        0x5eed_0002,
        "sweep pairs",
        |rng, tally, log| {
            let (reference, secs) = SWEEP_CSV.reference();
            sweep_pairs(rng, &SWEEP_CSV, (reference.path(), secs), 8, tally, log);
        },
    );
}

// ---------------------------------------------------------------------------------------------
// Commands without a journal: run again from the start.

/// Whether something is so of a command's folder.
type Probe = Box<dyn Fn(&Path) -> bool>;

/// Checks of an interrupted process, which ran in the folder given.
type Check = Box<dyn Fn(&Log, &Path, &Run, Ended)>;

/// A command run again, the same, after each interruption.
struct Rerun {
    /// Its arguments; it runs in a folder of its own, its outputs in relative paths there.
    args: Vec<String>,
    /// Whether it stops on SIGINT and SIGTERM with exit code 130 (else they end it at once).
    handles: bool,
    /// Whether the temporary file of its last moments is in its folder (`None`: it has none).
    writing: Option<Probe>,
    /// Whether it will find a cache in its folder, and so run shorter.
    warm: Probe,
    /// Its checks of an interrupted process, which ran in the folder given.
    check: Check,
    /// Whether two reports (stdout) say the same.
    same_report: fn(&[u8], &[u8]) -> bool,
}

/// An uninterrupted run: its folder, its report and its wall time, cold and, for a command
/// with a cache, warm (a second run in the same folder, which finds the cache).
struct Reference {
    dir: tempfile::TempDir,
    stdout: Vec<u8>,
    secs: f64,
    warm_secs: f64,
}

fn reference(args: &[String], same_report: fn(&[u8], &[u8]) -> bool, cached: bool) -> Reference {
    let dir = tempfile::tempdir().unwrap();
    let mut secs = [f64::NAN; 2];
    let mut stdout = Vec::new();
    for s in &mut secs[..1 + usize::from(cached)] {
        // Started as the interrupted ones are (one worker thread), so that its time is theirs.
        let begun = Instant::now();
        let out = spawn(dir.path(), args).wait_with_output().unwrap();
        *s = begun.elapsed().as_secs_f64();
        assert!(out.status.success(), "{}", text(&out.stderr));
        assert!(stdout.is_empty() || same_report(&stdout, &out.stdout));
        stdout = out.stdout;
    }
    Reference {
        dir,
        stdout,
        secs: secs[0],
        warm_secs: secs[1],
    }
}

fn same_bytes(a: &[u8], b: &[u8]) -> bool {
    a == b
}

/// A [`Rerun`] interrupted `steps` times in a row, then run to its end (on every core, the
/// others on one worker thread: the results do not depend on it): its folder must hold the
/// uninterrupted run's files alone, byte for byte, and its report be the same. Kill points:
/// a few milliseconds after the start, a drawn fraction (0 to 1.2) of an uninterrupted run's
/// time, the moment its temporary file appears, after its end.
fn rerun_chain(
    rng: &mut Rng,
    (cmd, reference): (&Rerun, &Reference),
    steps: usize,
    tally: &mut Tally,
    log: &mut Log,
) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for step in 0..steps {
        let secs = if (cmd.warm)(d) {
            reference.warm_secs
        } else {
            reference.secs
        };
        let signal = rng.signal();
        let r = rng.below(20);
        let when = if r < 3 {
            When::Start(rng.below(20_000))
        } else if r < 15 || (r < 19 && cmd.writing.is_none()) {
            When::Timed((rng.unit() * 1.2 * secs * 1e6) as u64)
        } else if r < 19 {
            When::Writing
        } else {
            When::Exited
        };
        log.note(format!("step {step}: {} at {when:?}", signal.name()));
        let mut writing = || cmd.writing.as_ref().is_some_and(|w| w(d));
        let run = run_and_signal(d, &cmd.args, signal, when, None, &mut writing);
        let stderr = run.stderr();
        log.note(format!(
            "  process {}, {}: {}",
            run.pid,
            run.out.status,
            stderr.trim()
        ));
        ensure!(log, !stderr.contains("panicked"), "a panic");
        let Some(how) = ended(&run, cmd.handles) else {
            log.fail("an exit status the command does not document")
        };
        (cmd.check)(log, d, &run, how);
        if how == Ended::Finished {
            ensure!(
                log,
                (cmd.same_report)(&run.out.stdout, &reference.stdout),
                "finished with another report: {}",
                text(&run.out.stdout)
            );
            same_files(log, reference.dir.path(), d);
        }
        tally.add(&run, how);
    }
    log.note(format!("finish: `{}`", cmd.args.join(" ")));
    let out = run_in(d, &cmd.args);
    ensure!(
        log,
        out.status.success(),
        "the finishing run failed: {}",
        text(&out.stderr)
    );
    ensure!(
        log,
        (cmd.same_report)(&out.stdout, &reference.stdout),
        "the finishing run's report differs: {}",
        text(&out.stdout)
    );
    same_files(log, reference.dir.path(), d);
    tally.chains += 1;
}

/// Two runs of a [`Rerun`] started together in one folder, `rounds` times, the second after a
/// pseudo-random offset: one is refused naming the other, or both run in turn, each with the
/// uninterrupted report; the folder ends with the uninterrupted files alone.
fn rerun_pairs(
    rng: &mut Rng,
    (cmd, reference): (&Rerun, &Reference),
    rounds: usize,
    tally: &mut Tally,
    log: &mut Log,
) {
    for round in 0..rounds {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        log.note(format!("pair {round}: `{}` twice", cmd.args.join(" ")));
        let mut a = spawn(d, &cmd.args);
        offset(rng, &mut a, reference.secs, log);
        let b = spawn(d, &cmd.args);
        let (pa, pb) = (a.id(), b.id());
        let (oa, ob) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let how = judge_pair(log, (pa, &oa), (pb, &ob));
        log.note(format!("  {how}"));
        for o in [&oa, &ob].into_iter().filter(|o| o.status.success()) {
            ensure!(
                log,
                (cmd.same_report)(&o.stdout, &reference.stdout),
                "another report: {}",
                text(&o.stdout)
            );
        }
        same_files(log, reference.dir.path(), d);
        *tally.pairs.entry(how).or_default() += 1;
    }
}

/// `optimize --json --out search` of `budget` simulations of `t_end` s, and its uninterrupted
/// run. An interrupted search's `history.csv`, where there is one, is the beginning of the
/// uninterrupted one's (a search is deterministic for its seed; it is renamed into place whole);
/// one that exits 130 reports its simulations, and its history holds them all, whole lines.
fn search(budget: u64, t_end: &str) -> (Rerun, Reference) {
    let args = strings(&[
        "optimize",
        "--vary",
        "F=50:300",
        "--vary",
        "omega=10:60",
        "--t-end",
        t_end,
        "--budget",
        &budget.to_string(),
        "--json",
        "--out",
        "search",
    ]);
    let reference = reference(&args, same_bytes, false);
    let full = std::fs::read(reference.dir.path().join("search/history.csv")).unwrap();
    let check = move |log: &Log, d: &Path, run: &Run, how: Ended| {
        let found = std::fs::read(d.join("search/history.csv")).ok();
        if let Some(h) = &found {
            ensure!(
                log,
                full.starts_with(h),
                "`history.csv` is not the beginning of the uninterrupted search's:\n{}",
                text(h)
            );
        }
        if how != Ended::Interrupted {
            return;
        }
        let stderr = run.stderr();
        if run.out.stdout.is_empty() {
            ensure!(
                log,
                stderr.contains("before any simulation finished"),
                "interrupted without a report"
            );
            return;
        }
        let v: serde_json::Value = serde_json::from_slice(&run.out.stdout).unwrap();
        let n = v["simulations"].as_u64().unwrap();
        let h = found.unwrap_or_default();
        let lines = h.iter().filter(|&&b| b == b'\n').count() as u64;
        ensure!(
            log,
            lines == n + 1 && h.ends_with(b"\n"),
            "{n} simulations reported, {lines} lines in `history.csv`"
        );
        ensure!(
            log,
            stderr.contains(&format!("interrupted after {n} of {budget} simulations")),
            "the interruption is not reported"
        );
    };
    let cmd = Rerun {
        args,
        handles: true,
        writing: None,
        warm: Box::new(|_| false),
        check: Box::new(check),
        same_report: same_bytes,
    };
    (cmd, reference)
}

/// Whether two `control --json` reports say the same, but for whether the map was read from
/// the cache and how many simulations that took.
fn same_control(a: &[u8], b: &[u8]) -> bool {
    let strip = |bytes: &[u8]| {
        let mut v: serde_json::Value = serde_json::from_slice(bytes).ok()?;
        let map = v.get_mut("map")?.as_object_mut()?;
        map.remove("cached")?;
        map.remove("simulations")?;
        Some(v)
    };
    strip(a).is_some() && strip(a) == strip(b)
}

/// The files of `control`'s cache folder whose names say that they are temporary.
fn cache_temporaries(d: &Path) -> bool {
    listing(&d.join("cache")).iter().any(|n| n.contains(".tmp"))
}

/// `control --json --cache-dir cache --out plots` on a map of `points`² runs of `t_end` s, and
/// its uninterrupted run. An interrupted one never leaves a map other than the uninterrupted
/// one (it is written whole, through a rename).
fn control(points: &str, t_end: &str) -> (Rerun, Reference) {
    let args = strings(&[
        "control",
        "--t-end",
        t_end,
        "--points",
        points,
        "--target-speed",
        "0.05",
        "--json",
        "--cache-dir",
        "cache",
        "--out",
        "plots",
    ]);
    let reference = reference(&args, same_control, true);
    let maps = listing(&reference.dir.path().join("cache"));
    assert_eq!(maps.len(), 1, "{maps:?}");
    let name = format!("cache/{}", maps[0]);
    let map = std::fs::read(reference.dir.path().join(&name)).unwrap();
    let warm_name = name.clone();
    let check = move |log: &Log, d: &Path, _: &Run, _: Ended| {
        if let Ok(found) = std::fs::read(d.join(&name)) {
            ensure!(
                log,
                found == map,
                "the cached map is not the uninterrupted one's"
            );
        }
    };
    let cmd = Rerun {
        args,
        handles: false,
        writing: Some(Box::new(cache_temporaries)),
        warm: Box::new(move |d| d.join(&warm_name).exists()),
        check: Box::new(check),
        same_report: same_control,
    };
    (cmd, reference)
}

/// `reproduce --out rep`, and its uninterrupted run (3 s).
fn reproduce() -> (Rerun, Reference) {
    let args = strings(&["reproduce", "--out", "rep"]);
    let reference = reference(&args, same_bytes, false);
    let cmd = Rerun {
        args,
        handles: false,
        writing: None,
        warm: Box::new(|_| false),
        check: Box::new(|_, _, _, _| {}),
        same_report: same_bytes,
    };
    (cmd, reference)
}

/// Searches, three chains of five interruptions in a row, SIGINT and SIGTERM stopping them with
/// the best point so far (exit code 130), run again to the uninterrupted report, history and
/// plots (see [`search`] and [`rerun_chain`]).
#[test]
fn interrupted_searches_run_again_to_the_uninterrupted_files() {
    tallied(
        "interrupted_searches_run_again_to_the_uninterrupted_files",
        0x5eed_0003,
        "optimize chains",
        |rng, tally, log| {
            let (cmd, reference) = search(2000, "5");
            for _ in 0..3 {
                rerun_chain(rng, (&cmd, &reference), 5, tally, log);
            }
        },
    );
}

/// Two searches into one `--out` folder never corrupt it (see [`rerun_pairs`]).
#[test]
fn two_searches_into_one_folder_never_corrupt_it() {
    tallied(
        "two_searches_into_one_folder_never_corrupt_it",
        0x5eed_0004,
        "optimize pairs",
        |rng, tally, log| {
            let (cmd, reference) = search(2000, "5");
            rerun_pairs(rng, (&cmd, &reference), 8, tally, log);
        },
    );
}

/// `control`, three chains of five interruptions in a row, before, while and after it computes
/// and caches its map, run again to the uninterrupted report, cached map and plots, and nothing
/// else in the cache: no lock or temporary file left by a killed process.
#[test]
fn interrupted_controls_run_again_to_the_uninterrupted_map_and_report() {
    tallied(
        "interrupted_controls_run_again_to_the_uninterrupted_map_and_report",
        0x5eed_0005,
        "control chains",
        |rng, tally, log| {
            let (cmd, reference) = control("60", "1");
            for _ in 0..3 {
                rerun_chain(rng, (&cmd, &reference), 5, tally, log);
            }
        },
    );
}

/// Two `control`s computing one map into one cache (and drawing into one folder) never
/// corrupt it (see [`rerun_pairs`]): the second is refused while the first computes the map,
/// or reads the map the first cached.
#[test]
fn two_controls_on_one_cache_never_corrupt_it() {
    tallied(
        "two_controls_on_one_cache_never_corrupt_it",
        0x5eed_0006,
        "control pairs",
        |rng, tally, log| {
            let (cmd, reference) = control("60", "1");
            rerun_pairs(rng, (&cmd, &reference), 8, tally, log);
        },
    );
}

/// `reproduce`, killed three times in a row (it has no journal and no signal handler), run
/// again to the uninterrupted report, tables and figures. A few seconds a run: one chain here,
/// more in the long test.
#[test]
fn a_killed_reproduce_runs_again_to_the_uninterrupted_report() {
    tallied(
        "a_killed_reproduce_runs_again_to_the_uninterrupted_report",
        0x5eed_0007,
        "reproduce chain",
        |rng, tally, log| {
            let (cmd, reference) = reproduce();
            rerun_chain(rng, (&cmd, &reference), 3, tally, log);
        },
    );
}

// ---------------------------------------------------------------------------------------------
// The defects these tests found, each fixed.

/// Start `args` in `dir` and SIGKILL it the moment `seen` holds, up to `tries` times (`reset`
/// clearing the folder before each), until a kill leaves what `left` says: the try that did.
fn kill_when_seen(
    dir: &Path,
    args: &[String],
    reset: impl Fn(),
    seen: impl Fn() -> bool,
    left: impl Fn() -> bool,
    tries: usize,
) -> Option<usize> {
    (1..=tries).find(|_| {
        reset();
        let mut child = spawn(dir, args);
        if until(&mut child, &seen, Duration::ZERO) {
            send(&child, Signal::Kill);
        }
        child.wait().unwrap();
        left()
    })
}

/// A sweep killed between creating its journal and writing the journal's head (its first two
/// lines) leaves an empty journal: 35 of 200 SIGKILLs sent the moment the journal appeared did.
/// `--resume` used to refuse it with "no `# vibrobot-sweep` line" (exit code 1) until it was
/// deleted by hand. It holds no row: the resume starts it over, and writes the uninterrupted
/// result; so for a head cut anywhere short (a journal's head is one write, so a kill leaves it
/// whole or absent, but nothing in it can be lost).
#[test]
fn a_sweep_killed_as_it_creates_its_journal_resumes() {
    let (reference, _) = SWEEP_CSV.reference();
    let uninterrupted = std::fs::read(reference.path().join(SWEEP_CSV.out)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let journal = d.join("map.csv.journal");
    let clear = || {
        for f in listing(d) {
            std::fs::remove_file(d.join(f)).unwrap();
        }
    };
    let empty = || std::fs::metadata(&journal).is_ok_and(|m| m.len() == 0);
    let args = SWEEP_CSV.args(1, false);
    let caught = kill_when_seen(d, &args, clear, || journal.exists(), empty, 200);
    eprintln!("an empty journal left by the kill of try {caught:?}");
    // The head, whole: the journal's first two lines once it holds rows.
    let head = (0..20)
        .find_map(|_| {
            clear();
            let run = run_and_signal(
                d,
                &args,
                Signal::Kill,
                When::Rows(1),
                Some(&journal),
                &mut || false,
            );
            assert!(ended(&run, true).is_some(), "{}", run.out.status);
            let bytes = std::fs::read(&journal).ok()?;
            let mut lines = bytes.split_inclusive(|&b| b == b'\n');
            Some([lines.next()?, lines.next()?].concat())
        })
        .expect("a journal with rows");
    assert!(head.ends_with(b"\n") && head.starts_with(b"# vibrobot-sweep {"));
    let first_line = head.iter().position(|&b| b == b'\n').unwrap();
    for cut in [0, first_line / 2, first_line + 1, head.len() - 1] {
        clear();
        std::fs::write(&journal, &head[..cut]).unwrap();
        // Without --resume it is still kept.
        let out = run_in(d, &SWEEP_CSV.args(2, false));
        assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
        assert_eq!(std::fs::read(&journal).unwrap(), &head[..cut]);
        let out = run_in(d, &SWEEP_CSV.args(2, true));
        assert!(out.status.success(), "cut at {cut}: {}", text(&out.stderr));
        assert_eq!(listing(d), [SWEEP_CSV.out]);
        assert_eq!(std::fs::read(d.join(SWEEP_CSV.out)).unwrap(), uninterrupted);
    }
}

/// `control` killed after writing its map's temporary file and before renaming it into place
/// left the file (`speed-map-KEY.csv.tmp` followed by its process id) in the cache for ever:
/// the next computation of the map wrote, and renamed, one of its own. The temporary file is
/// now the map's alone under its lock, and the next computation writes over it and renames it.
#[test]
fn a_control_killed_while_caching_its_map_leaves_no_temporary_file() {
    let (cmd, reference) = control("21", "1");
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cache = d.join("cache");
    let clear = || {
        let _ = std::fs::remove_dir_all(&cache);
    };
    let maps = listing(&reference.dir.path().join("cache"));
    let left = || {
        let names = listing(&cache);
        !names.contains(&maps[0]) && names.iter().any(|n| n.contains(".tmp"))
    };
    let caught = kill_when_seen(d, &cmd.args, clear, || cache_temporaries(d), left, 200);
    eprintln!("a temporary file left by the kill of try {caught:?}");
    if caught.is_none() {
        // What such a kill leaves, should none have landed in time (the last try's map removed).
        clear();
        std::fs::create_dir_all(&cache).unwrap();
        let map = std::fs::read(reference.dir.path().join("cache").join(&maps[0])).unwrap();
        std::fs::write(
            cache.join(format!("{}.tmp", maps[0])),
            &map[..map.len() / 2],
        )
        .unwrap();
    }
    let out = run_in(d, &cmd.args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(same_control(&out.stdout, &reference.stdout));
    same_files(&Log(Vec::new()), reference.dir.path(), d);
}

/// `control` killed between renaming its map into place and deleting its lock file left the
/// lock file beside the map for ever (holding no lock: its holder was dead), since a complete
/// map is read without the lock. A reader now takes such a lock file over, which deletes it;
/// one that is held is left to its holder.
#[test]
fn a_control_killed_just_after_caching_its_map_leaves_no_lock_file() {
    let (cmd, reference) = control("21", "1");
    let d = reference.dir.path();
    let map = &listing(&d.join("cache"))[0];
    let lock = d.join("cache").join(format!("{map}.lock"));
    // What the kill leaves: the dead holder's id, and no lock.
    std::fs::write(&lock, "4194303\n").unwrap();
    let out = run_in(d, &cmd.args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(same_control(&out.stdout, &reference.stdout));
    assert_eq!(&listing(&d.join("cache")), std::slice::from_ref(map));
    // Held, it is not taken from its holder.
    let held = std::fs::File::create(&lock).unwrap();
    held.lock().unwrap();
    let out = run_in(d, &cmd.args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(lock.exists());
}

/// A process that takes over the lock file of a killed sweep holds the lock a moment before it
/// writes its id there: a second sweep refused in that moment was told that the output was "in
/// use by process N", N the killed sweep (found by [`two_sweeps_on_one_output_never_corrupt_it`]
/// under load: two `--resume` started together after a SIGKILL). It now waits past an id of no
/// running process for the holder's own (or takes the lock, should that holder end first).
#[test]
fn a_refusal_names_the_new_holder_of_a_killed_sweeps_lock_not_the_killed_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let lock = d.join("map.csv.lock");
    // The killed holder's id, and a new holder (this process) that has the lock but has not
    // written its id yet: it does 200 ms later.
    std::fs::write(&lock, "4194303\n").unwrap();
    let held = std::fs::File::options()
        .read(true)
        .write(true)
        .open(&lock)
        .unwrap();
    held.lock().unwrap();
    let writer = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(200));
        let mut f = &held;
        f.set_len(0).unwrap();
        std::io::Write::write_all(&mut f, format!("{}\n", std::process::id()).as_bytes()).unwrap();
        held
    });
    let out = run_in(d, &SWEEP_CSV.args(1, true));
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("in use by process {}", std::process::id())),
        "{stderr}"
    );
    drop(writer.join().unwrap());
}

// ---------------------------------------------------------------------------------------------
// The long version.

/// [`interrupted_sweeps_resume_to_the_uninterrupted_files`] on 10,000-point grids,
/// `VIBROBOT_INTERRUPTION_CHAINS` chains of eight interruptions per format.
#[test]
#[ignore = "long: minutes"]
fn long_sweep_chains() {
    tallied(
        "long_sweep_chains",
        0x10_0001,
        "long sweep chains",
        |rng, tally, log| {
            let csv = Sweep {
                grid: &["omega=10:60:100", "F=50:300:100"],
                t_end: "1",
                out: "map.csv",
            };
            let parquet = Sweep {
                grid: &["F=50:300:100", "omega=10:60:100"],
                t_end: "1",
                out: "map.parquet",
            };
            for case in [&csv, &parquet] {
                let (reference, secs) = case.reference();
                for _ in 0..long_chains() {
                    sweep_chain(rng, case, reference.path(), 8, tally, log);
                }
                sweep_pairs(
                    rng,
                    case,
                    (reference.path(), secs),
                    long_chains(),
                    tally,
                    log,
                );
            }
        },
    );
}

/// The searches', controls' and `reproduce`'s chains and pairs, bigger:
/// `VIBROBOT_INTERRUPTION_CHAINS` chains of eight interruptions each (`reproduce`: a quarter
/// as many, of four).
#[test]
#[ignore = "long: minutes"]
fn long_rerun_chains() {
    let begun = Instant::now();
    let mut rng = Rng::new(0x10_0002);
    let mut log = Log::new("long_rerun_chains", &rng);
    for (what, (cmd, reference)) in [
        ("long optimize", search(5000, "5")),
        ("long control", control("100", "2")),
    ] {
        let mut tally = Tally::default();
        let begun = Instant::now();
        for _ in 0..long_chains() {
            rerun_chain(&mut rng, (&cmd, &reference), 8, &mut tally, &mut log);
        }
        rerun_pairs(
            &mut rng,
            (&cmd, &reference),
            long_chains(),
            &mut tally,
            &mut log,
        );
        tally.report(what, begun);
    }
    let mut tally = Tally::default();
    let begun_rep = Instant::now();
    let (cmd, reference) = reproduce();
    for _ in 0..long_chains().div_ceil(4) {
        rerun_chain(&mut rng, (&cmd, &reference), 4, &mut tally, &mut log);
    }
    rerun_pairs(
        &mut rng,
        (&cmd, &reference),
        long_chains().div_ceil(4),
        &mut tally,
        &mut log,
    );
    tally.report("long reproduce", begun_rep);
    eprintln!("long_rerun_chains: {:.1} s", begun.elapsed().as_secs_f64());
}
