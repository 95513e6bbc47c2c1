//! The sections of `afford bench`: each measures one part of afford on fixed, seeded data and
//! returns named figures (the keys of `afford bench --json`).

pub mod agent;
pub mod env;
pub mod features;
pub mod learner;
pub mod learner_large;
pub mod mesh;
pub mod reproduce;
pub mod session;

use serde::Serialize;
use std::time::Instant;

/// One measured figure of a benchmark section.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    /// Dotted key, `section.name`, as printed by `afford bench --json`.
    pub key: String,
    /// The measured value (a median where the measurement is repeated).
    pub value: f64,
    /// Unit or kind of the value, for the table.
    pub unit: &'static str,
    /// The target, for the table (for example `<= 10`), if it has one.
    pub target: Option<&'static str>,
}

impl Figure {
    /// A figure with a target.
    pub fn new(key: &str, value: f64, unit: &'static str, target: Option<&'static str>) -> Self {
        Self {
            key: key.to_string(),
            value,
            unit,
            target,
        }
    }
}

/// A benchmark section: its name and the function that measures it.
pub struct Section {
    /// The name given to `--only`.
    pub name: &'static str,
    /// Runs the measurements.
    pub run: fn() -> anyhow::Result<Vec<Figure>>,
    /// Whether `afford bench` runs it without `--only` (not the long sections).
    pub by_default: bool,
}

/// Every section, in the order `afford bench` runs them.
pub const SECTIONS: &[Section] = &[
    Section {
        name: "env",
        run: env::run,
        by_default: true,
    },
    Section {
        name: "features",
        run: features::run,
        by_default: true,
    },
    Section {
        name: "learner",
        run: learner::run,
        by_default: true,
    },
    Section {
        name: "learner-large",
        run: learner_large::run,
        by_default: false,
    },
    Section {
        name: "agent",
        run: agent::run,
        by_default: true,
    },
    Section {
        name: "session",
        run: session::run,
        by_default: true,
    },
    Section {
        name: "reproduce",
        run: reproduce::run,
        by_default: true,
    },
];

/// Runs `f` `reps` times after one warm-up and returns the median wall time in seconds.
pub fn median_seconds(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut times: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Runs `f` on a fresh `setup()` `reps` times after one warm-up and returns the median wall
/// time of `f` alone in seconds (neither the setup nor dropping what `f` returns is timed): for
/// a measured step that changes its input.
pub fn median_seconds_with<T, R>(
    reps: usize,
    mut setup: impl FnMut() -> T,
    mut f: impl FnMut(T) -> R,
) -> f64 {
    drop(f(setup()));
    let mut times: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let input = setup();
            let t = Instant::now();
            let output = f(input);
            let elapsed = t.elapsed().as_secs_f64();
            drop(output);
            elapsed
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}
