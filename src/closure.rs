//! Wrench closure at a pose, two independent ways, plus the seed paper's fundamental-wrench
//! analysis and tension distribution.
//!
//! * [`sign_test`]: rank n and some (n+1)-cable sub-robot whose Cramer null vector (signed
//!   maximal minors) is strictly one-signed. Exact wherever no n×n minor is zero; on minor zero
//!   sets it may say "not closed" where the full robot is closed (Carathéodory), a set of measure
//!   zero.
//! * [`closure_margin`]: the linear program `max t s.t. A f = 0, f_i ≥ t, Σ f = 1` (clarabel).
//!   Closure iff rank n and t > 0; t is the closure margin.
//! * [`fundamental_analysis`]: for each cable i, `min ‖τ‖ s.t. A τ = -A_i, τ ≥ 0` (a QP); the
//!   solutions are the columns of T*. The pose is wrench-closed iff every column exists.
//! * [`tension_distribution`]: the least-norm `f` within the cables' limits with `A f = -w`.
//!
//! The solvers' answers are accurate to their tolerances (about 1e-8), not to machine precision.

use crate::error::ErrorClass;
use crate::kinematics::{structure_matrix, KinematicsError, Pose};
use crate::minors::{MinorSet, MinorsError};
use crate::robot::Robot;
use crate::tolerance::{LP_RESOLUTION, MARGIN_TOL, RANK_TOL, RESIDUAL_TOL, TENSION_RIDGE};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use nalgebra::DMatrix;
use serde::Serialize;

/// Errors raised by the closure tests.
#[derive(Debug, thiserror::Error)]
pub enum ClosureError {
    /// The pose is invalid.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// Too many minors.
    #[error(transparent)]
    Minors(#[from] MinorsError),
    /// The wrench has the wrong number of components or a non-finite one.
    #[error("wrench: expected {expected} finite components for this robot, got {got:?}")]
    Wrench {
        /// n.
        expected: usize,
        /// What was given.
        got: Vec<f64>,
    },
    /// The solver failed to set up (a malformed problem; a bug, reported rather than panicking).
    #[error("the LP solver failed to set up ({0}); this is a bug in cdpr-boundary, please report it with the robot file and the request")]
    Solver(String),
}

impl ClosureError {
    /// What kind of failure this is.
    pub fn class(&self) -> ErrorClass {
        match self {
            ClosureError::Kinematics(e) => e.class(),
            ClosureError::Minors(e) => e.class(),
            ClosureError::Wrench { .. } => ErrorClass::BadInput,
            ClosureError::Solver(_) => ErrorClass::Solver,
        }
    }
}

/// Rank of `a` with relative tolerance [`RANK_TOL`].
pub fn rank(a: &DMatrix<f64>) -> usize {
    let sv = a.clone().singular_values();
    let max = sv.iter().fold(0.0f64, |x, &y| x.max(y));
    sv.iter().filter(|&&s| s > RANK_TOL * max).count()
}

/// Outcome of the sign test.
#[derive(Debug, Clone, PartialEq)]
pub struct SignTest {
    /// Some sub-robot's null vector is strictly one-signed.
    pub closed: bool,
    /// The first such sub-robot (index into [`MinorSet::sub_robots`]).
    pub sub_robot: Option<usize>,
    /// min over minors of |Δ_K| / Π‖A_j‖: how close the pose is to a minor zero set.
    pub min_relative_minor: f64,
}

/// The sign test on a structure matrix (any column scaling with positive factors).
pub fn sign_test(a: &DMatrix<f64>, set: &MinorSet) -> SignTest {
    let mut values = Vec::with_capacity(set.minors.len());
    let n = a.nrows();
    set.evaluate(a.as_slice(), &mut values);
    let norms: Vec<f64> = (0..a.ncols()).map(|j| a.column(j).norm()).collect();
    let min_relative_minor = set
        .minors
        .iter()
        .zip(&values)
        .map(|(k, v)| {
            v.abs()
                / k.iter()
                    .map(|&c| norms[c])
                    .product::<f64>()
                    .max(f64::MIN_POSITIVE)
        })
        .fold(f64::INFINITY, f64::min);
    debug_assert_eq!(n, set.n);
    let sub_robot = set.closing_sub_robot(&values);
    SignTest {
        closed: sub_robot.is_some(),
        sub_robot,
        min_relative_minor,
    }
}

/// Column-major dense to CSC, dropping exact zeros.
fn csc(rows: usize, cols: usize, at: impl Fn(usize, usize) -> f64) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(cols + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..cols {
        for i in 0..rows {
            let v = at(i, j);
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}

fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap_or_default()
}

struct Solved {
    status: SolverStatus,
    x: Vec<f64>,
}

fn solve(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Result<Solved, ClosureError> {
    let mut s = DefaultSolver::new(p, q, a, b, cones, settings())
        .map_err(|e| ClosureError::Solver(e.to_string()))?;
    s.solve();
    Ok(Solved {
        status: s.solution.status,
        x: s.solution.x.clone(),
    })
}

fn solved(st: SolverStatus) -> bool {
    matches!(st, SolverStatus::Solved | SolverStatus::AlmostSolved)
}

/// The closure margin: `max t s.t. A f = 0, f_i ≥ t, Σ f = 1`. `None` when no f with `A f = 0`
/// and `Σ f = 1` exists (then the pose is not closed either).
pub fn closure_margin(a: &DMatrix<f64>) -> Result<Option<(f64, Vec<f64>)>, ClosureError> {
    let (n, m) = (a.nrows(), a.ncols());
    let nv = m + 1;
    let p = CscMatrix::zeros((nv, nv));
    let mut q = vec![0.0; nv];
    q[m] = -1.0;
    let rows = n + 1 + m;
    let cons = csc(rows, nv, |i, j| {
        if i < n {
            if j < m {
                a[(i, j)]
            } else {
                0.0
            }
        } else if i == n {
            if j < m {
                1.0
            } else {
                0.0
            }
        } else {
            let k = i - n - 1;
            if j == m {
                1.0
            } else if j == k {
                -1.0
            } else {
                0.0
            }
        }
    });
    let mut b = vec![0.0; rows];
    b[n] = 1.0;
    let cones = [ZeroConeT(n + 1), NonnegativeConeT(m)];
    let s = solve(&p, &q, &cons, &b, &cones)?;
    if solved(s.status) {
        Ok(Some((s.x[m], s.x[..m].to_vec())))
    } else {
        Ok(None)
    }
}

/// `a` with every row scaled to unit largest magnitude. `A f = 0` and `D A f = 0` have the same
/// solutions for any positive diagonal D, so closure and rank are unchanged; but a row of tiny
/// entries (the moments of cables whose lines nearly meet in one point) is otherwise met only
/// to the solver's absolute tolerance, which can make a pose look closed that is not.
pub fn equilibrated(a: &DMatrix<f64>) -> DMatrix<f64> {
    let mut b = a.clone();
    for mut row in b.row_iter_mut() {
        let m = row.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if m > 0.0 {
            row /= m;
        }
    }
    b
}

/// LP verdict: rank n and margin above [`MARGIN_TOL`], on the row-equilibrated matrix.
pub fn lp_closed(a: &DMatrix<f64>) -> Result<bool, ClosureError> {
    Ok(lp_closed_with_margin(a)?.0)
}

/// [`lp_closed`] and the LP's optimal margin on the row-equilibrated matrix (`None` where the
/// matrix is rank-deficient or no balanced f exists): a margin within [`LP_RESOLUTION`] of zero
/// is a verdict the solver's tolerances cannot back.
pub fn lp_closed_with_margin(a: &DMatrix<f64>) -> Result<(bool, Option<f64>), ClosureError> {
    let a = equilibrated(a);
    if rank(&a) < a.nrows() {
        return Ok((false, None));
    }
    let margin = closure_margin(&a)?.map(|(t, _)| t);
    Ok((margin.is_some_and(|t| t > MARGIN_TOL), margin))
}

/// The closure LP's verdict where it is certain: `Some(true)` when it found tensions
/// `f ≥ t > 0` that stay positive after the least correction making `A f = 0` exact
/// (`t > 2 ‖A f‖ / σ_min(A)`, so an exactly balanced strictly positive f exists for this matrix);
/// `Some(false)` when the margin is at most [`MARGIN_TOL`] on a matrix not nearly rank-deficient
/// (condition above [`LP_RESOLUTION`]); `None` otherwise (the LP's tolerances cannot decide, as
/// for cables nearly through one point). `a` should be row-equilibrated ([`equilibrated`]).
pub fn certified_closure(a: &DMatrix<f64>) -> Result<Option<bool>, ClosureError> {
    let sv = a.clone().singular_values();
    let (smin, smax) = (sv.min(), sv.max());
    let well_posed = a.nrows() <= a.ncols() && smin > LP_RESOLUTION * smax;
    match closure_margin(a)? {
        Some((t, f)) if t > MARGIN_TOL => {
            let f = nalgebra::DVector::from_vec(f);
            let residual = (a * &f).norm();
            Ok((smin > 0.0 && t > 2.0 * residual / smin).then_some(true))
        }
        _ => Ok(well_posed.then_some(false)),
    }
}

/// The fundamental-wrench analysis: column i of T* (the least-norm nonnegative τ with
/// `A τ = -A_i`), or `None` where no such τ exists.
pub fn fundamental_analysis(a: &DMatrix<f64>) -> Result<Vec<Option<Vec<f64>>>, ClosureError> {
    let (n, m) = (a.nrows(), a.ncols());
    let p = csc(m, m, |i, j| if i == j { 1.0 } else { 0.0 });
    let q = vec![0.0; m];
    let cons = csc(n + m, m, |i, j| {
        if i < n {
            a[(i, j)]
        } else if i - n == j {
            -1.0
        } else {
            0.0
        }
    });
    let cones = [ZeroConeT(n), NonnegativeConeT(m)];
    (0..m)
        .map(|i| {
            let mut b = vec![0.0; n + m];
            for r in 0..n {
                b[r] = -a[(r, i)];
            }
            let s = solve(&p, &q, &cons, &b, &cones)?;
            Ok(solved(s.status).then(|| s.x.iter().map(|&t| t.max(0.0)).collect()))
        })
        .collect()
}

/// What a wrench-feasibility request asks for: tension limits, the required wrench set and (for a
/// slice) the grid. The wrench-feasible workspace is computed from it by `feasible`; it lives here,
/// with the pose-level tests, so that a [`SliceSpec`](crate::SliceSpec) can carry it.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct FeasibleSpec {
    /// Every cable's least tension, newtons (default: each cable's `force_min`, else 0).
    pub force_min: Option<f64>,
    /// Every cable's greatest tension, newtons (default: each cable's `force_max`; required).
    pub force_max: Option<f64>,
    /// External wrenches on the platform (n components each); the set is their convex hull.
    /// Empty: the zero wrench.
    pub wrenches: Vec<Vec<f64>>,
    /// A box of external wrenches, `[lo, hi]` per component (added to the hull).
    pub wrench_box: Option<Vec<[f64; 2]>>,
    /// A payload's mass, kg: its weight is added to every wrench.
    pub payload: Option<f64>,
    /// The payload's centre of mass in the platform frame, metres (default: the origin).
    pub com: Option<[f64; 3]>,
    /// A slice's grid: cells along the box's longer side (default
    /// `DEFAULT_FEASIBLE_CELLS`, 64).
    pub resolution: Option<usize>,
}

/// A tension distribution for an external wrench.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tension {
    /// Whether `A f = -w` holds within the limits.
    pub feasible: bool,
    /// The tensions, newtons (least norm if feasible, least residual otherwise).
    pub forces: Vec<f64>,
    /// ‖A f + w‖ of the returned forces.
    pub residual: f64,
}

/// The least-norm tensions `f`, `force_min ≤ f ≤ force_max` (default 0 ≤ f), with `A f = -w`;
/// if there is none, the `f` within limits with the least residual ‖A f + w‖.
pub fn tension_distribution(
    a: &DMatrix<f64>,
    wrench: &[f64],
    limits: &[(f64, Option<f64>)],
) -> Result<Tension, ClosureError> {
    let n = a.nrows();
    if wrench.len() != n || wrench.iter().any(|w| !w.is_finite()) {
        return Err(ClosureError::Wrench {
            expected: n,
            got: wrench.to_vec(),
        });
    }
    // Solve in units of the problem's own force scale, so that the solvers' tolerances and the
    // "balanced" test are relative to the wrench and the limits, not to one newton.
    let scale = wrench
        .iter()
        .map(|w| w.abs())
        .chain(
            limits
                .iter()
                .flat_map(|l| [l.0.abs(), l.1.map_or(0.0, f64::abs)]),
        )
        .fold(0.0f64, f64::max);
    if !(scale > 0.0) {
        return tension_distribution_scaled(a, wrench, limits);
    }
    let w: Vec<f64> = wrench.iter().map(|x| x / scale).collect();
    let l: Vec<(f64, Option<f64>)> = limits
        .iter()
        .map(|&(lo, hi)| (lo / scale, hi.map(|h| h / scale)))
        .collect();
    let t = tension_distribution_scaled(a, &w, &l)?;
    Ok(Tension {
        feasible: t.feasible,
        residual: t.residual * scale,
        forces: t.forces.iter().map(|f| f * scale).collect(),
    })
}

/// [`tension_distribution`] for a wrench and limits of order one.
fn tension_distribution_scaled(
    a: &DMatrix<f64>,
    wrench: &[f64],
    limits: &[(f64, Option<f64>)],
) -> Result<Tension, ClosureError> {
    let (n, m) = (a.nrows(), a.ncols());
    let upper: Vec<(usize, f64)> = limits
        .iter()
        .enumerate()
        .filter_map(|(i, l)| l.1.map(|h| (i, h)))
        .collect();
    let nb = m + upper.len();
    let bound_rows = |off: usize| {
        let up = upper.clone();
        move |i: usize, j: usize| -> f64 {
            let k = i - off;
            if k < m {
                if k == j {
                    -1.0
                } else {
                    0.0
                }
            } else if up[k - m].0 == j {
                1.0
            } else {
                0.0
            }
        }
    };
    let mut bb = Vec::with_capacity(nb);
    bb.extend(limits.iter().map(|l| -l.0));
    bb.extend(upper.iter().map(|u| u.1));
    // Feasibility problem with least norm.
    let p = csc(m, m, |i, j| if i == j { 1.0 } else { 0.0 });
    let q = vec![0.0; m];
    let br = bound_rows(n);
    let cons = csc(n + nb, m, |i, j| if i < n { a[(i, j)] } else { br(i, j) });
    let mut b: Vec<f64> = wrench.iter().map(|w| -w).collect();
    b.extend(&bb);
    let s = solve(&p, &q, &cons, &b, &[ZeroConeT(n), NonnegativeConeT(nb)])?;
    let residual_of = |f: &[f64]| -> f64 {
        (0..n)
            .map(|r| {
                let v: f64 = (0..m).map(|j| a[(r, j)] * f[j]).sum::<f64>() + wrench[r];
                v * v
            })
            .sum::<f64>()
            .sqrt()
    };
    if solved(s.status) {
        let res = residual_of(&s.x);
        if res <= RESIDUAL_TOL * (1.0 + wrench.iter().map(|w| w.abs()).fold(0.0, f64::max)) {
            return Ok(Tension {
                feasible: true,
                residual: res,
                forces: s.x,
            });
        }
    }
    // Least residual: min ‖A f + w‖² within limits (plus a tiny ridge for uniqueness).
    let ata = a.transpose() * a;
    let ridge = TENSION_RIDGE;
    let p = csc(m, m, |i, j| {
        if j >= i {
            2.0 * ata[(i, j)] + if i == j { ridge } else { 0.0 }
        } else {
            0.0
        }
    });
    let w = nalgebra::DVector::from_column_slice(wrench);
    let q: Vec<f64> = (a.transpose() * w).iter().map(|x| 2.0 * x).collect();
    let br = bound_rows(0);
    let cons = csc(nb, m, br);
    let s = solve(&p, &q, &cons, &bb, &[NonnegativeConeT(nb)])?;
    let forces = if s.x.len() == m { s.x } else { vec![0.0; m] };
    let residual = residual_of(&forces);
    Ok(Tension {
        feasible: residual
            <= RESIDUAL_TOL * (1.0 + wrench.iter().map(|w| w.abs()).fold(0.0, f64::max)),
        residual,
        forces,
    })
}

/// Everything the `pose` command reports.
#[derive(Debug, Clone, Serialize)]
pub struct PoseReport {
    /// Robot name.
    pub robot: String,
    /// Robot kind.
    pub kind: String,
    /// The pose.
    pub pose: PoseJson,
    /// Rank of A.
    pub rank: usize,
    /// The LP's verdict.
    pub wrench_closure: bool,
    /// The LP's margin t (null where the LP is infeasible).
    pub closure_margin: Option<f64>,
    /// The sign test's verdict.
    pub sign_test: bool,
    /// Cables (1-based) of the sub-robot that closes the pose by the sign test, if any.
    pub closing_sub_robot: Option<Vec<usize>>,
    /// min |Δ_K| / Π‖A_j‖ over minors.
    pub min_relative_minor: f64,
    /// The structure matrix, n rows of m numbers.
    pub structure_matrix: Vec<Vec<f64>>,
    /// The fundamental-wrench analysis.
    pub fundamental: Fundamental,
    /// The tension distribution, when a wrench was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tension: Option<Tension>,
}

/// A pose as reported.
#[derive(Debug, Clone, Serialize)]
pub struct PoseJson {
    /// Position, metres.
    pub position: Vec<f64>,
    /// Orientation, degrees (`[a, b, g]` spatial, `[phi]` planar, `[]` point kinds).
    pub orientation_deg: Vec<f64>,
}

/// The matrix T* and the cables whose fundamental wrench nothing balances.
#[derive(Debug, Clone, Serialize)]
pub struct Fundamental {
    /// m rows × m columns; `T_star[r][i]` is τ_r for wrench w_i; a column of nulls where
    /// infeasible.
    #[serde(rename = "T_star")]
    pub t_star: Vec<Vec<Option<f64>>>,
    /// 1-based cable numbers whose fundamental wrench has no balancing τ ≥ 0.
    pub unbalanced: Vec<usize>,
    /// The paper's theorem: every column exists (and rank n).
    pub all_balanced: bool,
}

/// Runs every test of this module at one pose.
pub fn analyze_pose(
    robot: &Robot,
    pose: &Pose,
    wrench: Option<&[f64]>,
) -> Result<PoseReport, ClosureError> {
    let a = structure_matrix(robot, pose)?;
    let (n, m) = (a.nrows(), a.ncols());
    let set = MinorSet::new(m, n)?;
    let rk = rank(&a);
    let st = sign_test(&a, &set);
    let margin = closure_margin(&equilibrated(&a))?;
    let closed = rk == n && margin.as_ref().is_some_and(|(t, _)| *t > MARGIN_TOL);
    let cols = fundamental_analysis(&a)?;
    let mut t_star = vec![vec![None; m]; m];
    let mut unbalanced = Vec::new();
    for (i, c) in cols.iter().enumerate() {
        match c {
            Some(tau) => {
                for r in 0..m {
                    t_star[r][i] = Some(tau[r]);
                }
            }
            None => unbalanced.push(i + 1),
        }
    }
    let tension = match wrench {
        Some(w) => {
            let limits: Vec<(f64, Option<f64>)> = robot
                .cables
                .iter()
                .map(|c| (c.force_min.unwrap_or(0.0), c.force_max))
                .collect();
            Some(tension_distribution(&a, w, &limits)?)
        }
        None => None,
    };
    let dim = robot.kind.dim();
    let orientation_deg = match robot.kind {
        crate::robot::RobotKind::Spatial => pose.orientation_deg.to_vec(),
        crate::robot::RobotKind::Planar => vec![pose.orientation_deg[2]],
        _ => vec![],
    };
    Ok(PoseReport {
        robot: robot.name.clone(),
        kind: robot.kind.as_str().to_string(),
        pose: PoseJson {
            position: pose.position[..dim].to_vec(),
            orientation_deg,
        },
        rank: rk,
        wrench_closure: closed,
        closure_margin: margin.map(|(t, _)| t),
        sign_test: st.closed,
        closing_sub_robot: st
            .sub_robot
            .map(|s| set.sub_robots[s].cables.iter().map(|c| c + 1).collect()),
        min_relative_minor: st.min_relative_minor,
        structure_matrix: (0..n)
            .map(|r| (0..m).map(|j| a[(r, j)]).collect())
            .collect(),
        fundamental: Fundamental {
            t_star,
            all_balanced: unbalanced.is_empty() && rk == n,
            unbalanced,
        },
        tension,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::builtin;

    #[test]
    fn triangle_inside_and_outside() {
        let r = builtin("point-triangle").unwrap();
        let set = MinorSet::new(3, 2).unwrap();
        let inside = structure_matrix(&r, &Pose::at([0.2, 0.3, 0.0])).unwrap();
        let outside = structure_matrix(&r, &Pose::at([0.7, 0.6, 0.0])).unwrap();
        assert!(sign_test(&inside, &set).closed);
        assert!(!sign_test(&outside, &set).closed);
        assert!(lp_closed(&inside).unwrap());
        assert!(!lp_closed(&outside).unwrap());
        let (t, f) = closure_margin(&inside).unwrap().unwrap();
        assert!(t > 0.01 && (f.iter().sum::<f64>() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn lemma_one_diagonal_is_zero() {
        let r = builtin("kntu8").unwrap();
        let a = structure_matrix(&r, &Pose::at([0.0, 0.0, -0.05])).unwrap();
        let cols = fundamental_analysis(&a).unwrap();
        for (i, c) in cols.iter().enumerate() {
            let tau = c.as_ref().expect("kntu8 centre is wrench-closed");
            assert!(tau[i].abs() < 1e-6, "tau_{i}{i} = {}", tau[i]);
        }
    }

    #[test]
    fn tension_balances_gravity_at_ipanema_centre() {
        let r = builtin("ipanema1").unwrap();
        let a = structure_matrix(&r, &Pose::at([0.0, 0.0, 1.0])).unwrap();
        let limits: Vec<_> = r
            .cables
            .iter()
            .map(|c| (c.force_min.unwrap_or(0.0), c.force_max))
            .collect();
        let t = tension_distribution(&a, &[0.0, 0.0, -98.1, 0.0, 0.0, 0.0], &limits).unwrap();
        assert!(t.feasible, "{t:?}");
        assert!(t.residual < 1e-5);
        assert!(t
            .forces
            .iter()
            .all(|&f| (-1e-6..=720.0 + 1e-6).contains(&f)));
        let t = tension_distribution(&a, &[0.0, 0.0, -1e6, 0.0, 0.0, 0.0], &limits).unwrap();
        assert!(!t.feasible && t.residual > 1.0);
    }
}
