//! The machine-readable result shape of `fdem verify` and `fdem bench` (DESIGN §11):
//! `{"case": .., "passed": .., "rows": [{"params": {..}, "errors": {..}, "tolerance": {..},
//! "wall_s": ..}]}`; benchmarks carry `"metrics"` instead of `"errors"`. Relative errors are
//! fractions, not percent.

use serde::Serialize;
use serde_json::{Map, Value};

/// One row: a parameter combination and what was measured for it.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Row {
    pub params: Map<String, Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub errors: Option<Map<String, Value>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metrics: Option<Map<String, Value>>,
    /// Upper bounds on errors; a row passes when every bounded error is within its bound.
    #[serde(skip_serializing_if = "Map::is_empty")]
    pub tolerance: Map<String, Value>,
    pub wall_s: f64,
}

impl Row {
    pub fn new() -> Self {
        Row::default()
    }
    pub fn param(mut self, k: &str, v: impl Into<Value>) -> Self {
        self.params.insert(k.into(), v.into());
        self
    }
    pub fn error(mut self, k: &str, v: f64) -> Self {
        self.errors
            .get_or_insert_with(Map::new)
            .insert(k.into(), num(v));
        self
    }
    pub fn metric(mut self, k: &str, v: f64) -> Self {
        self.metrics
            .get_or_insert_with(Map::new)
            .insert(k.into(), num(v));
        self
    }
    pub fn tolerance(mut self, k: &str, v: f64) -> Self {
        self.tolerance.insert(k.into(), num(v));
        self
    }
    pub fn wall(mut self, s: f64) -> Self {
        self.wall_s = s;
        self
    }

    /// True when every error that has a tolerance is finite and within it.
    pub fn passed(&self) -> bool {
        let errors = self.errors.clone().unwrap_or_default();
        self.tolerance.iter().all(|(k, tol)| {
            let e = errors.get(k).and_then(Value::as_f64);
            matches!((e, tol.as_f64()), (Some(e), Some(t)) if e.is_finite() && e <= t)
        })
    }
}

/// NaN and infinities are not JSON: they are written as null (and fail any tolerance).
fn num(v: f64) -> Value {
    serde_json::Number::from_f64(v)
        .map(Value::Number)
        .unwrap_or(Value::Null)
}

/// The result of one verification or benchmark case.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub case: String,
    pub passed: bool,
    pub rows: Vec<Row>,
    /// Files written (plots), relative to the working directory.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<String>,
    /// Figures that qualify the comparison (regime numbers, ratios), one sentence each.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

impl Report {
    /// A report whose `passed` is derived from its rows and any extra checks.
    pub fn new(case: &str, rows: Vec<Row>, extra_checks_passed: bool) -> Report {
        let passed = extra_checks_passed && rows.iter().all(Row::passed);
        Report {
            case: case.into(),
            passed,
            rows,
            files: vec![],
            notes: vec![],
        }
    }
}

/// Wall-clock timing of a closure, s.
pub fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = std::time::Instant::now();
    let out = f();
    (out, t.elapsed().as_secs_f64())
}

/// Settings shared by every verification and benchmark case.
#[derive(Debug, Clone)]
pub struct CaseOptions {
    /// Where the shipped scenes are (`scenes/`).
    pub scenes_dir: std::path::PathBuf,
    /// Where plots and other files go.
    pub out_dir: std::path::PathBuf,
    /// Thread count for parallel solvers (0 = rayon's default).
    pub threads: usize,
    /// What the cases that take them use (`fdem bench coupling-curve`): one scene instead of
    /// the case's own, the run length in solid steps, the sync windows to sweep.
    pub scene: Option<std::path::PathBuf>,
    pub steps: Option<u64>,
    pub windows: Option<Vec<u64>>,
    /// The schemes to sweep (names of the case's own list).
    pub schemes: Option<Vec<String>>,
}

/// A runnable verification or benchmark case of `fdem verify` / `fdem bench`.
#[derive(Clone, Copy)]
pub struct Case {
    pub name: &'static str,
    pub about: &'static str,
    pub run: fn(&CaseOptions) -> crate::Result<Report>,
}
