//! Independent verification of a traced slice: random points classified by the closure linear
//! program (which never looks at minors) and by the traced result (point in polygon).
//!
//! A disagreement is acceptable when the point lies within 2× the tolerance of the traced
//! boundary (the polyline is only within the tolerance of the true curve), or where the LP
//! cannot decide: its optimal margin within [`LP_RESOLUTION`] of zero (closure that needs a
//! tension ratio below about 1e-6, as where anchors are 1e-8 apart, is inside in exact
//! arithmetic and beyond the solver's tolerances), and the direct sign test on the exact minors
//! of the structure matrix agrees with the traced result. Such points are reported, marked, and
//! not counted against the result. The report also estimates the area by Monte Carlo, with its
//! standard error, beside the traced area.
//!
//! The classifier is a trait, so that a 3-D mesh can later be verified the same way.

use crate::closure::{lp_closed_with_margin, sign_test, ClosureError};
use crate::feasible::{lp_feasible, FeasibleSlice, Required};
use crate::kinematics::{Frame, KinematicsError};
use crate::minors::MinorSet;
use crate::robot::Robot;
use crate::slice::SliceResult;
use crate::tolerance::{ACCEPT_TOLERANCES, LP_RESOLUTION};

/// Default number of random points.
pub const DEFAULT_SAMPLES: usize = 10_000;

/// The most random points accepted: a million closure LPs take about a minute (about 50 µs
/// each); more would run for hours without a word.
pub const MAX_SAMPLES: usize = 1_000_000;

/// A traced result that can say whether a point is inside and how far it is from the boundary.
pub trait Classifier {
    /// Dimension of the points (2 for slices, 3 for meshes).
    fn dim(&self) -> usize;
    /// The sampling box, per coordinate.
    fn sample_box(&self) -> Vec<[f64; 2]>;
    /// Whether the point is inside the traced workspace.
    fn inside(&self, p: &[f64]) -> bool;
    /// Distance to the traced boundary.
    fn boundary_distance(&self, p: &[f64]) -> f64;
    /// The robot pose position of a sample point.
    fn position(&self, p: &[f64]) -> [f64; 3];
    /// The tolerance of the traced result.
    fn tolerance(&self) -> f64;
    /// Traced measure (area or volume).
    fn measure(&self) -> f64;
    /// The orientation the result was computed at, degrees `[a, b, g]` (planar kinds: g is phi).
    fn orientation_deg(&self) -> [f64; 3];
    /// For a wrench-feasible result, its limits and required set: the points are then checked by
    /// the tension LP over every vertex of the set instead of the closure LP.
    fn required(&self) -> Option<&Required> {
        None
    }
}

impl Classifier for SliceResult {
    fn dim(&self) -> usize {
        2
    }
    fn sample_box(&self) -> Vec<[f64; 2]> {
        // The analysed part of the box holds the whole workspace (the effective anchors' hull):
        // sampling there spends no points where nothing can be closed.
        self.analysis_bounds.unwrap_or(self.bounds).to_vec()
    }
    fn inside(&self, p: &[f64]) -> bool {
        self.contains([p[0], p[1]])
    }
    fn boundary_distance(&self, p: &[f64]) -> f64 {
        SliceResult::boundary_distance(self, [p[0], p[1]])
    }
    fn position(&self, p: &[f64]) -> [f64; 3] {
        SliceResult::position(self, [p[0], p[1]])
    }
    fn tolerance(&self) -> f64 {
        self.tolerance
    }
    fn measure(&self) -> f64 {
        self.workspace.area
    }
    fn orientation_deg(&self) -> [f64; 3] {
        orientation_triple(&self.orientation_deg)
    }
}

impl Classifier for FeasibleSlice {
    fn dim(&self) -> usize {
        2
    }
    fn sample_box(&self) -> Vec<[f64; 2]> {
        self.bounds.to_vec()
    }
    fn inside(&self, p: &[f64]) -> bool {
        self.contains([p[0], p[1]])
    }
    fn boundary_distance(&self, p: &[f64]) -> f64 {
        self.workspace.boundary_distance([p[0], p[1]])
    }
    fn position(&self, p: &[f64]) -> [f64; 3] {
        let mut q = [0.0; 3];
        q[self.axes[0].index()] = p[0];
        q[self.axes[1].index()] = p[1];
        if let Some((a, v)) = self.fixed {
            q[a.index()] = v;
        }
        q
    }
    fn tolerance(&self) -> f64 {
        self.tolerance
    }
    fn measure(&self) -> f64 {
        self.workspace.area
    }
    fn orientation_deg(&self) -> [f64; 3] {
        orientation_triple(&self.orientation_deg)
    }
    fn required(&self) -> Option<&Required> {
        Some(&self.required)
    }
}

/// The orientation `[a, b, g]` of a reported one (`[a, b, g]` spatial, `[phi]` planar, `[]`
/// point kinds).
pub fn orientation_triple(reported: &[f64]) -> [f64; 3] {
    match *reported {
        [a, b, g] => [a, b, g],
        [phi] => [0.0, 0.0, phi],
        _ => [0.0; 3],
    }
}

/// One point where the LP and the traced result disagree.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Disagreement {
    /// The point (free-axis coordinates).
    pub point: Vec<f64>,
    /// The LP's verdict.
    pub lp: bool,
    /// The traced result's verdict.
    pub traced: bool,
    /// Distance to the traced boundary.
    pub distance: f64,
    /// The LP cannot decide this point: its margin is within [`LP_RESOLUTION`] of zero, and the
    /// direct sign test on the structure matrix's minors agrees with the traced result.
    pub lp_blind: bool,
}

/// The outcome of [`verify`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VerifyReport {
    /// Points drawn.
    pub samples: usize,
    /// Points skipped because a cable has zero length there.
    pub skipped: usize,
    /// Points where both agree.
    pub agree: usize,
    /// Every disagreement.
    pub disagreements: Vec<Disagreement>,
    /// Largest accepted distance (ACCEPT_TOLERANCES × tolerance).
    pub accept_distance: f64,
    /// Monte Carlo estimate of the measure from the LP verdicts.
    pub estimate: f64,
    /// Its standard error.
    pub std_error: f64,
    /// The traced measure.
    pub traced: f64,
}

impl VerifyReport {
    /// Every disagreement lies within the accepted distance of the boundary, or where the LP
    /// cannot decide ([`Disagreement::lp_blind`]).
    pub fn passed(&self) -> bool {
        self.disagreements
            .iter()
            .all(|d| d.distance <= self.accept_distance || d.lp_blind)
    }
}

/// A small deterministic generator (SplitMix64), so that `--seed` reproduces a run exactly.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Errors raised by [`verify`].
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    /// The sample count is out of range.
    #[error("{samples} random points: must be between 1 and {MAX_SAMPLES}")]
    Samples {
        /// The count asked for.
        samples: usize,
    },
    /// The closure LP failed.
    #[error(transparent)]
    Closure(#[from] ClosureError),
}

impl VerifyError {
    /// What kind of failure this is.
    pub fn class(&self) -> crate::error::ErrorClass {
        match self {
            VerifyError::Samples { .. } => crate::error::ErrorClass::BadInput,
            VerifyError::Closure(e) => e.class(),
        }
    }
}

/// Points between two calls of [`verify_with_progress`]'s callback.
pub const VERIFY_PROGRESS_STRIDE: usize = 1000;

/// Classifies `samples` uniform random points of the classifier's box with the closure LP and
/// with the classifier.
///
/// ```
/// use cdpr_boundary::{builtin, compute_slice, verify, SliceSpec};
///
/// let robot = builtin("kntu8").unwrap();
/// let slice = compute_slice(&robot, &SliceSpec::z(-0.05)).unwrap();
/// let report = verify(&robot, &slice, 500, 1).unwrap();
/// assert!(report.passed());
/// ```
pub fn verify(
    robot: &Robot,
    traced: &dyn Classifier,
    samples: usize,
    seed: u64,
) -> Result<VerifyReport, VerifyError> {
    verify_with_progress(robot, traced, samples, seed, &mut |_, _| {})
}

/// [`verify`], calling `progress(done, total)` every [`VERIFY_PROGRESS_STRIDE`] points and at
/// the end (for a progress bar: 10^6 LPs are about a minute).
pub fn verify_with_progress(
    robot: &Robot,
    traced: &dyn Classifier,
    samples: usize,
    seed: u64,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<VerifyReport, VerifyError> {
    if !(1..=MAX_SAMPLES).contains(&samples) {
        return Err(VerifyError::Samples { samples });
    }
    let frame = Frame::new(robot, traced.orientation_deg());
    let bx = traced.sample_box();
    let volume: f64 = bx.iter().map(|b| b[1] - b[0]).product();
    let mut rng = SplitMix64(seed);
    let mut agree = 0;
    let mut skipped = 0;
    let mut inside_lp = 0usize;
    let mut disagreements = Vec::new();
    let mut sets = None;
    let mut p = vec![0.0; traced.dim()];
    for i in 0..samples {
        if i % VERIFY_PROGRESS_STRIDE == 0 {
            progress(i, samples);
        }
        for (k, b) in bx.iter().enumerate() {
            p[k] = b[0] + (b[1] - b[0]) * rng.next_f64();
        }
        let pos = traced.position(&p);
        let a = match frame.structure_matrix(&pos) {
            Ok(a) => a,
            Err(KinematicsError::ZeroLength { .. }) => {
                skipped += 1;
                continue;
            }
            Err(e) => return Err(ClosureError::from(e).into()),
        };
        // The closure LP's verdict, and its margin for the controllable workspace.
        let (lp, margin) = match traced.required() {
            Some(req) => (lp_feasible(&a, req)?, None),
            None => lp_closed_with_margin(&a)?,
        };
        let tr = traced.inside(&p);
        if lp {
            inside_lp += 1;
        }
        if lp == tr {
            agree += 1;
        } else {
            let lp_blind = margin.is_some_and(|t| t.abs() <= LP_RESOLUTION) && {
                let set = sets.get_or_insert_with(|| MinorSet::new(a.ncols(), a.nrows()));
                matches!(set, Ok(set) if sign_test(&a, set).closed == tr)
            };
            disagreements.push(Disagreement {
                point: p.clone(),
                lp,
                traced: tr,
                distance: traced.boundary_distance(&p),
                lp_blind,
            });
        }
    }
    progress(samples, samples);
    let used = (samples - skipped).max(1) as f64;
    let frac = inside_lp as f64 / used;
    Ok(VerifyReport {
        samples,
        skipped,
        agree,
        disagreements,
        accept_distance: ACCEPT_TOLERANCES * traced.tolerance(),
        estimate: frac * volume,
        std_error: (frac * (1.0 - frac) / used).sqrt() * volume,
        traced: traced.measure(),
    })
}
