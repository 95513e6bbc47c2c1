//! Progress as plain lines, for a standard error that is not a terminal (a pipe, a log file, a
//! notebook), where indicatif's bars draw nothing: every [`EVERY`] one line of the units done,
//! the time elapsed and an estimate of the rest, and one more when the work ends.
//!
//! The count is polled from beside the work rather than pushed by it, so the work's own code
//! needs no hook: a comparison's runs are counted in its folder (a run is finished when its
//! `checkpoints.csv` exists), an explorer's trials on its bar, which counts them even hidden.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

use indicatif::ProgressBar;

use crate::compare::runner::CHECKPOINTS_FILE;

/// The time between two lines.
pub const EVERY: Duration = Duration::from_secs(5);

/// Where the lines go.
pub type Sink<'a> = &'a (dyn Fn(&str) + Sync);

/// Standard error when it is not a terminal (a terminal shows the bars instead), else nowhere.
pub fn stderr_lines() -> Option<Sink<'static>> {
    (!std::io::stderr().is_terminal()).then_some(&print_line as Sink<'static>)
}

/// Progress goes to standard error, never to standard output (which carries results).
#[allow(clippy::print_stderr)]
fn print_line(line: &str) {
    eprintln!("{line}");
}

/// `afford: <what>: <done>/<total> <unit> done, <s> s elapsed, ETA <s> s`; the estimate is the
/// mean time per unit so far times the units left (`?` before the first).
pub fn line(what: &str, unit: &str, done: u64, total: u64, elapsed: Duration) -> String {
    let seconds = elapsed.as_secs_f64();
    let eta = if done == 0 {
        "?".to_string()
    } else {
        let left = total.saturating_sub(done) as f64;
        format!("{:.0} s", seconds / done as f64 * left)
    };
    format!("afford: {what}: {done}/{total} {unit} done, {seconds:.1} s elapsed, ETA {eta}")
}

/// A count of units done, polled while the work runs.
pub struct Progress<'a> {
    what: &'a str,
    unit: &'a str,
    count: Box<dyn Fn() -> (u64, u64) + Sync + 'a>,
}

impl<'a> Progress<'a> {
    /// Units of `unit` (plural) of the work `what`: `count()` gives those done and the total.
    pub fn new(what: &'a str, unit: &'a str, count: impl Fn() -> (u64, u64) + Sync + 'a) -> Self {
        Self {
            what,
            unit,
            count: Box::new(count),
        }
    }

    /// The runs of a comparison folder `out` (those of `ids`) finished so far.
    pub fn runs(what: &'a str, out: &Path, ids: Vec<String>) -> Self {
        let finished: Vec<PathBuf> = ids
            .iter()
            .map(|id| out.join("runs").join(id).join(CHECKPOINTS_FILE))
            .collect();
        let total = finished.len() as u64;
        Self::new(what, "runs", move || {
            let done = finished.iter().filter(|path| path.is_file()).count();
            (done as u64, total)
        })
    }

    /// The trials an explorer's `bar` has counted, of its length (which the run sets).
    pub fn trials(what: &'a str, bar: &ProgressBar) -> Self {
        let bar = bar.clone();
        Self::new(what, "trials", move || {
            (bar.position(), bar.length().unwrap_or(0))
        })
    }

    /// The line of the count now, `elapsed` after the start.
    fn line(&self, elapsed: Duration) -> String {
        let (done, total) = (self.count)();
        line(self.what, self.unit, done, total, elapsed)
    }

    /// Runs `work`, sending `sink` a line every `every` while it runs and one when it succeeds
    /// (a refusal stays the one line of its error; without a sink, just runs it).
    pub fn report<T, E>(
        &self,
        sink: Option<Sink>,
        every: Duration,
        work: impl FnOnce() -> Result<T, E>,
    ) -> Result<T, E> {
        let Some(sink) = sink else {
            return work();
        };
        let began = Instant::now();
        let (stop, stopped) = mpsc::channel::<()>();
        let result = std::thread::scope(|scope| {
            scope.spawn(move || {
                while let Err(RecvTimeoutError::Timeout) = stopped.recv_timeout(every) {
                    sink(&self.line(began.elapsed()));
                }
            });
            let result = work();
            drop(stop);
            result
        });
        if result.is_ok() {
            sink(&self.line(began.elapsed()));
        }
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn a_line_has_the_count_the_time_and_the_estimate() {
        let line = line("compare", "runs", 2, 6, Duration::from_secs(10));
        assert_eq!(
            line,
            "afford: compare: 2/6 runs done, 10.0 s elapsed, ETA 20 s"
        );
        let first = super::line("explore", "trials", 0, 6, Duration::from_millis(1500));
        assert!(
            first.ends_with("0/6 trials done, 1.5 s elapsed, ETA ?"),
            "{first}"
        );
    }

    #[test]
    fn lines_come_while_the_work_runs_and_once_at_its_end() {
        let lines = Mutex::new(Vec::new());
        let sink = |line: &str| lines.lock().unwrap().push(line.to_string());
        let progress = Progress::new("work", "units", || (3, 4));
        let value = progress.report(Some(&sink), Duration::from_millis(10), || {
            std::thread::sleep(Duration::from_millis(100));
            Ok::<_, ()>(7)
        });
        assert_eq!(value, Ok(7));
        let lines = lines.into_inner().unwrap();
        assert!(lines.len() >= 3, "{lines:?}");
        assert!(
            lines
                .iter()
                .all(|l| l.starts_with("afford: work: 3/4 units done, "))
        );
    }

    #[test]
    fn without_a_sink_the_work_just_runs() {
        let progress = Progress::new("work", "units", || (0, 1));
        assert_eq!(progress.report(None, EVERY, || Ok::<_, ()>(5)), Ok(5));
    }

    #[test]
    fn a_failed_work_ends_without_a_last_line() {
        let lines = Mutex::new(Vec::new());
        let sink = |line: &str| lines.lock().unwrap().push(line.to_string());
        let progress = Progress::new("work", "units", || (0, 1));
        let refused = progress.report(Some(&sink), EVERY, || Err::<(), _>("bad input"));
        assert_eq!(refused, Err("bad input"));
        assert!(lines.into_inner().unwrap().is_empty());
    }
}
