//! The wrench-feasible workspace: the poses where every wrench of a required set is balanced with
//! every tension within its limits `[f_min, f_max]`.
//!
//! **Model.** At a pose the cables can produce the wrenches `A f`, `f_min ≤ f ≤ f_max`: a zonotope
//! Z (the available wrench set). An external wrench `w` on the platform is balanced when
//! `A f = −w` for such an `f`, that is when `−w ∈ Z`. The required set W is the Minkowski sum of
//! the convex hull of the listed wrenches (default: the zero wrench), a box of wrenches
//! (`lo_k ≤ w_k ≤ hi_k`) and the payload's weight (mass times [`GRAVITY`] along −z, −y for planar
//! kinds, at its centre of mass); the pose is feasible when `−W ⊆ Z`.
//!
//! **Hyperplane shifting** (Bouchard, Gosselin & Moore 2010; Gouttefarde & Krut, ARK 2010): every
//! facet of Z is normal to `c_S`, the unit normal of the hyperplane spanned by an (n−1)-subset S
//! of independent columns, and lies at the support `h_Z(σc) = Σ_j max(σc·a_j f_min,j,
//! σc·a_j f_max,j)` (σ = ±1). So `−W ⊆ Z` iff for every S and σ
//! `m_{S,σ} = h_Z(σc_S) + min_{w∈W} σc_S·w ≥ 0`, and the **capacity margin** `min_{S,σ} m_{S,σ}`
//! is the Euclidean distance (in wrench space, newtons and newton-metres mixed as CASPR does)
//! from −W to the boundary of Z: positive inside, negative outside. Every facet hyperplane is
//! spanned by some independent (n−1)-subset, so enumerating the independent subsets finds them
//! all; a subset is taken as dependent when its elimination meets a pivot below
//! [`FACET_RANK_FRACTION`] of the columns' size.
//!
//! **Guaranteed:** the margin is the formula above evaluated in floating point (no sampling of
//! directions); its sign decides feasibility exactly up to rounding. The tests check it against
//! the tension LP (clarabel) along the binding direction and in random directions. **Not
//! guaranteed:** a facet from a subset whose columns are independent only to within
//! [`FACET_RANK_FRACTION`] is skipped, which can overestimate the margin of a pose where such a
//! thin facet binds (the slice's LP self-check is the second line).
//!
//! The slice of the feasible workspace is in [`slice`](crate::feasible::compute_feasible_slice).

pub use crate::closure::FeasibleSpec;
use crate::closure::{tension_distribution, ClosureError};
use crate::error::{short, ErrorClass};
use crate::kinematics::{rotation_matrix, Frame, KinematicsError};
use crate::minors::combinations;
use crate::robot::{Robot, RobotKind};
use nalgebra::DMatrix;

mod slice;

pub use slice::{
    compute_feasible_slice, FeasibleArcLabel, FeasibleSlice, FeasibleSliceError, FeasibleStats,
    DEFAULT_FEASIBLE_CELLS, FEASIBLE_CHECK_POINTS, MAX_FEASIBLE_CELLS, VERTEX_ON_FACET,
};

/// Standard gravity, m/s² (the payload's weight is its mass times this).
pub const GRAVITY: f64 = 9.80665;

/// A subset of n−1 columns whose elimination meets a pivot below this fraction of the largest
/// entry is taken as dependent (it spans no facet). Far below any conditioning that matters:
/// a facet that thin is also where the margin is continuous through a neighbour's facet.
pub const FACET_RANK_FRACTION: f64 = 1e-12;

/// The largest number of vertices of the required set (listed wrenches × box corners); the LP
/// checks solve one problem per vertex. 2^6 box corners times 64 wrenches.
pub const MAX_REQUIRED_VERTICES: usize = 4096;

/// Errors of a wrench-feasibility request.
#[derive(Debug, thiserror::Error)]
pub enum FeasibleError {
    /// A cable has no upper tension limit (none in the file and no `--force-max`).
    #[error("cable {cable} has no force_max (the robot file gives none): give --force-max N; the wrench-feasible workspace needs finite upper limits")]
    NoUpperLimit {
        /// 1-based cable.
        cable: usize,
    },
    /// A limit is not a finite number of the right sign, or the limits are out of order.
    #[error(
        "cable {cable}: tension limits [{lo}, {hi}] N: need finite 0 <= force_min < force_max"
    )]
    Limits {
        /// 1-based cable.
        cable: usize,
        /// Lower limit.
        lo: f64,
        /// Upper limit.
        hi: f64,
    },
    /// A wrench, box range, payload or centre of mass has the wrong number of components.
    #[error("{what}: expected {expected} components for a {kind} robot, got {got}")]
    Components {
        /// Which input.
        what: &'static str,
        /// How many were expected.
        expected: usize,
        /// How many were given.
        got: usize,
        /// The robot's kind.
        kind: RobotKind,
    },
    /// A value is not finite or out of its range.
    #[error("{what} = {}: {why}", short(*value))]
    Value {
        /// Which input.
        what: &'static str,
        /// The value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// The required set has too many vertices for the LP checks.
    #[error(
        "the required wrench set has {count} vertices (wrenches × box corners), more than {max}"
    )]
    TooManyVertices {
        /// Its vertices.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// The pose is not usable (a cable of zero length, non-finite coordinates).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The tension LP failed.
    #[error(transparent)]
    Closure(#[from] ClosureError),
}

impl FeasibleError {
    /// What kind of failure this is.
    pub fn class(&self) -> ErrorClass {
        match self {
            FeasibleError::Kinematics(e) => e.class(),
            FeasibleError::Closure(e) => e.class(),
            _ => ErrorClass::BadInput,
        }
    }
}

/// The resolved request at one orientation: per-cable limits and the required set.
#[derive(Debug, Clone, PartialEq)]
pub struct Required {
    /// `[f_min, f_max]` per cable, newtons.
    pub limits: Vec<[f64; 2]>,
    /// The listed wrenches (at least the zero wrench), n components each.
    pub points: Vec<Vec<f64>>,
    /// The box's ranges, `[0, 0]` per component when none.
    pub range: Vec<[f64; 2]>,
    /// The payload's weight as a wrench (zero when none).
    pub weight: Vec<f64>,
}

fn components(
    what: &'static str,
    v: &[f64],
    n: usize,
    kind: RobotKind,
) -> Result<(), FeasibleError> {
    if v.len() != n {
        return Err(FeasibleError::Components {
            what,
            expected: n,
            got: v.len(),
            kind,
        });
    }
    match v.iter().find(|x| !x.is_finite()) {
        Some(&x) => Err(FeasibleError::Value {
            what,
            value: x,
            why: "must be a finite number",
        }),
        None => Ok(()),
    }
}

impl Required {
    /// Resolves `spec` for `robot` at the orientation `deg` (the centre of mass turns with the
    /// platform).
    pub fn new(
        robot: &Robot,
        deg: [f64; 3],
        spec: &FeasibleSpec,
    ) -> Result<Required, FeasibleError> {
        let n = robot.dof();
        let kind = robot.kind;
        let mut limits = Vec::with_capacity(robot.cables.len());
        for (i, c) in robot.cables.iter().enumerate() {
            let lo = spec.force_min.or(c.force_min).unwrap_or(0.0);
            let hi = spec
                .force_max
                .or(c.force_max)
                .ok_or(FeasibleError::NoUpperLimit { cable: i + 1 })?;
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
                return Err(FeasibleError::Limits {
                    cable: i + 1,
                    lo,
                    hi,
                });
            }
            limits.push([lo, hi]);
        }
        for w in &spec.wrenches {
            components("--wrench", w, n, kind)?;
        }
        let points = if spec.wrenches.is_empty() {
            vec![vec![0.0; n]]
        } else {
            spec.wrenches.clone()
        };
        let range = match &spec.wrench_box {
            None => vec![[0.0; 2]; n],
            Some(r) => {
                let flat: Vec<f64> = r.iter().flatten().copied().collect();
                components("--wrench-box", &flat, 2 * n, kind)?;
                if let Some(b) = r.iter().find(|b| b[0] > b[1]) {
                    return Err(FeasibleError::Value {
                        what: "--wrench-box lower bound",
                        value: b[0],
                        why: "must not exceed its upper bound",
                    });
                }
                r.clone()
            }
        };
        let mut weight = vec![0.0; n];
        if let Some(mass) = spec.payload {
            if !(mass.is_finite() && mass >= 0.0) {
                return Err(FeasibleError::Value {
                    what: "--payload",
                    value: mass,
                    why: "must be a finite mass >= 0 kg",
                });
            }
            let com = spec.com.unwrap_or([0.0; 3]);
            components("--com", &com, 3, kind)?;
            let r = rotation_matrix(crate::kinematics::effective_orientation(kind, deg))
                * nalgebra::Vector3::from(com);
            let g = mass * GRAVITY;
            match kind {
                RobotKind::Spatial => {
                    let f = nalgebra::Vector3::new(0.0, 0.0, -g);
                    let mo = r.cross(&f);
                    weight.copy_from_slice(&[f.x, f.y, f.z, mo.x, mo.y, mo.z]);
                }
                RobotKind::Planar => weight.copy_from_slice(&[0.0, -g, -r.x * g]),
                RobotKind::PointSpatial => weight.copy_from_slice(&[0.0, 0.0, -g]),
                RobotKind::PointPlanar => weight.copy_from_slice(&[0.0, -g]),
            }
        }
        let req = Required {
            limits,
            points,
            range,
            weight,
        };
        let count = req.points.len() << req.range.iter().filter(|r| r[0] < r[1]).count();
        if count > MAX_REQUIRED_VERTICES {
            return Err(FeasibleError::TooManyVertices {
                count,
                max: MAX_REQUIRED_VERTICES,
            });
        }
        Ok(req)
    }

    /// The zero wrench with these limits (the controllable workspace's feasible cousin).
    pub fn at_rest(limits: Vec<[f64; 2]>, n: usize) -> Required {
        Required {
            limits,
            points: vec![vec![0.0; n]],
            range: vec![[0.0; 2]; n],
            weight: vec![0.0; n],
        }
    }

    /// The number of wrench components.
    pub fn dof(&self) -> usize {
        self.weight.len()
    }

    /// `min_{w ∈ W} d·w` and a vertex of W where it is attained.
    pub fn min_along(&self, d: &[f64]) -> (f64, Vec<f64>) {
        let (mut best, mut at) = (f64::INFINITY, 0);
        for (i, p) in self.points.iter().enumerate() {
            let v: f64 = p.iter().zip(d).map(|(a, b)| a * b).sum();
            if v < best {
                (best, at) = (v, i);
            }
        }
        let mut w = self.points[at].clone();
        for k in 0..d.len() {
            let r = self.range[k];
            let pick = if d[k] >= 0.0 { r[0] } else { r[1] };
            w[k] += pick + self.weight[k];
            best += d[k] * (pick + self.weight[k]);
        }
        (best, w)
    }

    /// `(min, max)` of `d·w` over W, without allocating (the hot path of a slice).
    pub fn range_along(&self, d: &[f64]) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &self.points {
            let v: f64 = p.iter().zip(d).map(|(a, b)| a * b).sum();
            lo = lo.min(v);
            hi = hi.max(v);
        }
        for (k, &dk) in d.iter().enumerate() {
            let r = self.range[k];
            let (a, b) = (dk * r[0], dk * r[1]);
            let g = dk * self.weight[k];
            lo += a.min(b) + g;
            hi += a.max(b) + g;
        }
        (lo, hi)
    }

    /// Every vertex of W (listed wrenches plus box corners plus the weight), in a fixed order.
    pub fn vertices(&self) -> Vec<Vec<f64>> {
        let free: Vec<usize> = (0..self.dof())
            .filter(|&k| self.range[k][0] < self.range[k][1])
            .collect();
        let mut out = Vec::with_capacity(self.points.len() << free.len());
        for p in &self.points {
            for mask in 0..(1usize << free.len()) {
                let mut w: Vec<f64> = (0..self.dof())
                    .map(|k| p[k] + self.range[k][0] + self.weight[k])
                    .collect();
                for (bit, &k) in free.iter().enumerate() {
                    if mask >> bit & 1 == 1 {
                        w[k] += self.range[k][1] - self.range[k][0];
                    }
                }
                out.push(w);
            }
        }
        out
    }

    /// The force scale of the problem: the largest limit or required component, newtons.
    pub fn force_scale(&self) -> f64 {
        let lim = self.limits.iter().map(|l| l[1]).fold(0.0, f64::max);
        let req = self
            .vertices()
            .iter()
            .flatten()
            .map(|x| x.abs())
            .fold(0.0, f64::max);
        lim.max(req)
    }

    /// The limits as [`tension_distribution`] takes them.
    pub fn lp_limits(&self) -> Vec<(f64, Option<f64>)> {
        self.limits.iter().map(|l| (l[0], Some(l[1]))).collect()
    }
}

/// A facet of the available wrench set: the hyperplane through the columns of `cables` (n−1 of
/// them, 0-based), on the side `sign`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FacetId {
    /// Index of the subset in [`Facets::subsets`].
    pub subset: u32,
    /// +1 or −1.
    pub sign: i8,
}

/// The capacity margin at one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Margin {
    /// The distance from −W to the boundary of the available wrench set, signed (negative:
    /// infeasible); newtons (moment rows in newton-metres). `-inf` when no facet exists (the
    /// columns span fewer than n−1 dimensions).
    pub value: f64,
    /// The binding facet.
    pub facet: Option<FacetId>,
    /// Its unit normal (the direction along which −W leaves Z first).
    pub normal: Vec<f64>,
    /// The required wrench (external) that binds: a vertex of W.
    pub wrench: Vec<f64>,
}

/// The (n−1)-subsets of the cables: every possible facet of the available wrench set.
#[derive(Debug, Clone)]
pub struct Facets {
    /// n.
    pub n: usize,
    /// m.
    pub m: usize,
    /// The subsets, 0-based cables, in lexicographic order.
    pub subsets: Vec<Vec<usize>>,
}

impl Facets {
    /// Every (n−1)-subset of m cables.
    pub fn new(m: usize, n: usize) -> Facets {
        Facets {
            n,
            m,
            subsets: combinations(m, n - 1),
        }
    }

    /// The facet's cables, 1-based.
    pub fn cables(&self, f: FacetId) -> Vec<usize> {
        self.subsets[f.subset as usize]
            .iter()
            .map(|c| c + 1)
            .collect()
    }

    /// `m_{S,σ}` for one facet (see the module docs), `None` when S is dependent; `a`
    /// column-major n×m with unit columns.
    pub fn facet_margin(&self, a: &[f64], f: FacetId, req: &Required) -> Option<f64> {
        let mut c = [0.0; 6];
        if !facet_normal(a, self.n, &self.subsets[f.subset as usize], &mut c) {
            return None;
        }
        let (plus, minus) = self.sides(a, &c, req);
        Some(if f.sign > 0 { plus } else { minus })
    }

    /// `(m_{S,+}, m_{S,−})` for the facet normal `c` (unit, n components used).
    fn sides(&self, a: &[f64], c: &[f64; 6], req: &Required) -> (f64, f64) {
        let n = self.n;
        let (mut hp, mut hm) = (0.0, 0.0);
        for j in 0..self.m {
            let col = &a[j * n..(j + 1) * n];
            let t: f64 = col.iter().zip(&c[..n]).map(|(x, y)| x * y).sum();
            let l = req.limits[j];
            if t > 0.0 {
                hp += t * l[1];
                hm -= t * l[0];
            } else {
                hp += t * l[0];
                hm -= t * l[1];
            }
        }
        let (lo, hi) = req.range_along(&c[..n]);
        // σ = +: h_Z(c) + min c·w; σ = −: h_Z(−c) + min (−c)·w = h_Z(−c) − max c·w.
        (hp + lo, hm - hi)
    }

    /// The capacity margin: the least `m_{S,σ}` over every facet; `a` column-major n×m with
    /// unit columns.
    pub fn margin(&self, a: &[f64], req: &Required) -> Margin {
        let n = self.n;
        let mut best = Margin {
            value: f64::NEG_INFINITY,
            facet: None,
            normal: vec![0.0; n],
            wrench: vec![0.0; n],
        };
        let mut dir = [0.0; 6];
        self.each_normal(a, |i, c| {
            let (plus, minus) = self.sides(a, c, req);
            for (sign, v) in [(1i8, plus), (-1, minus)] {
                if best.facet.is_none() || v < best.value {
                    best.value = v;
                    best.facet = Some(FacetId {
                        subset: i as u32,
                        sign,
                    });
                    for k in 0..n {
                        dir[k] = sign as f64 * c[k];
                    }
                    best.normal.copy_from_slice(&dir[..n]);
                }
            }
        });
        if best.facet.is_some() {
            best.wrench = req.min_along(&best.normal).1;
        }
        best
    }

    /// The margin's value only (the hot path of a slice).
    pub fn margin_value(&self, a: &[f64], req: &Required) -> f64 {
        let mut best = f64::INFINITY;
        let mut any = false;
        self.each_normal(a, |_, c| {
            any = true;
            let (plus, minus) = self.sides(a, c, req);
            best = best.min(plus).min(minus);
        });
        if any {
            best
        } else {
            f64::NEG_INFINITY
        }
    }

    /// Calls `f(subset index, unit normal)` for every independent subset, in the order of
    /// [`Facets::subsets`]: the normals of [`facet_normal`], with the Householder steps of a
    /// common prefix of columns shared by the subsets that start with it (lexicographic order
    /// changes mostly the last column: about 2.5× fewer operations than one QR per subset). A
    /// subset is dependent when a column's part orthogonal to the ones before it is below
    /// [`FACET_RANK_FRACTION`] of the largest entry of the columns so far.
    pub fn each_normal(&self, a: &[f64], mut f: impl FnMut(usize, &[f64; 6])) {
        match self.n {
            6 => self.each_normal_of::<6>(a, &mut f),
            3 => self.each_normal_of::<3>(a, &mut f),
            2 => self.each_normal_of::<2>(a, &mut f),
            _ => {}
        }
    }

    #[allow(clippy::needless_range_loop)]
    fn each_normal_of<const N: usize>(&self, a: &[f64], f: &mut dyn FnMut(usize, &[f64; 6])) {
        let r = N - 1;
        let m = self.m;
        // Per level: the Householder vector (rows level..N), its beta, the largest entry so far.
        let mut u = [[0.0f64; N]; N];
        let mut beta = [0.0f64; N];
        let mut big = [0.0f64; N];
        let mut cols = [0usize; N];
        // Completions of a prefix that ends at column c on level k (for the subset index).
        let completions = |c: usize, k: usize| binomial(m - c - 1, r - k - 1);
        let mut idx = 0usize;
        let mut level = 0usize;
        cols[0] = 0;
        loop {
            // Try column cols[level] at this level, or backtrack.
            let c = cols[level];
            if c + (r - level) > m {
                if level == 0 {
                    return;
                }
                level -= 1;
                cols[level] += 1;
                continue;
            }
            let mut x = [0.0f64; N];
            x.copy_from_slice(&a[c * N..(c + 1) * N]);
            let mut bg = if level == 0 { 0.0 } else { big[level - 1] };
            for v in &x {
                bg = bg.max(v.abs());
            }
            for j in 0..level {
                let mut dot = 0.0;
                for i in j..N {
                    dot += u[j][i] * x[i];
                }
                let g = beta[j] * dot;
                for i in j..N {
                    x[i] -= g * u[j][i];
                }
            }
            let mut norm2 = 0.0;
            for i in level..N {
                norm2 += x[i] * x[i];
            }
            let norm = norm2.sqrt();
            if !(norm > FACET_RANK_FRACTION * bg) {
                // Every subset through this prefix is dependent.
                idx += completions(c, level);
                cols[level] += 1;
                continue;
            }
            let alpha = if x[level] > 0.0 { -norm } else { norm };
            let u2 = norm2 - 2.0 * alpha * x[level] + alpha * alpha;
            let mut h = [0.0f64; N];
            h[level..].copy_from_slice(&x[level..]);
            h[level] -= alpha;
            u[level] = h;
            beta[level] = 2.0 / u2;
            big[level] = bg;
            if level + 1 < r {
                level += 1;
                cols[level] = c + 1;
                continue;
            }
            // A whole subset: Q e_N.
            let mut y = [0.0f64; N];
            y[N - 1] = 1.0;
            for j in (0..r).rev() {
                let mut dot = 0.0;
                for i in j..N {
                    dot += u[j][i] * y[i];
                }
                let g = beta[j] * dot;
                for i in j..N {
                    y[i] -= g * u[j][i];
                }
            }
            let len = y.iter().map(|t| t * t).sum::<f64>().sqrt();
            if len > 0.0 && len.is_finite() {
                let mut out = [0.0f64; 6];
                for k in 0..N {
                    out[k] = y[k] / len;
                }
                f(idx, &out);
            }
            idx += 1;
            cols[level] += 1;
        }
    }
}

/// C(n, k).
fn binomial(n: usize, k: usize) -> usize {
    if k > n {
        return 0;
    }
    (0..k).fold(1usize, |acc, i| acc * (n - i) / (i + 1))
}

/// The unit normal `c` of the hyperplane spanned by the columns `s` (n−1 of them) of the
/// column-major n×m matrix `a`: the last column of Q in the Householder QR of `A_S`. `false`
/// when the columns are dependent (a diagonal entry of R below [`FACET_RANK_FRACTION`] of the
/// largest entry).
pub fn facet_normal(a: &[f64], n: usize, s: &[usize], c: &mut [f64; 6]) -> bool {
    debug_assert_eq!(s.len() + 1, n);
    match n {
        6 => normal_of::<6>(a, s, c),
        3 => normal_of::<3>(a, s, c),
        2 => normal_of::<2>(a, s, c),
        _ => false,
    }
}

/// [`facet_normal`] for n = N (sizes known to the compiler: unrolled, no bounds checks).
#[allow(clippy::needless_range_loop)]
fn normal_of<const N: usize>(a: &[f64], s: &[usize], c: &mut [f64; 6]) -> bool {
    let r = N - 1;
    let mut v = [[0.0f64; N]; N];
    let mut big = 0.0f64;
    for (j, &col) in s.iter().enumerate().take(r) {
        v[j].copy_from_slice(&a[col * N..(col + 1) * N]);
        for x in &v[j] {
            big = big.max(x.abs());
        }
    }
    if !(big > 0.0) {
        return false;
    }
    // Householder vectors, stored in place of the columns (rows j..N of column j).
    let mut beta = [0.0f64; N];
    for j in 0..r {
        let mut norm2 = 0.0;
        for i in j..N {
            norm2 += v[j][i] * v[j][i];
        }
        let norm = norm2.sqrt();
        if !(norm > FACET_RANK_FRACTION * big) {
            return false;
        }
        let alpha = if v[j][j] > 0.0 { -norm } else { norm };
        // |u|² = |x|² − 2 α x_j + α² with u = x − α e_j.
        let u2 = norm2 - 2.0 * alpha * v[j][j] + alpha * alpha;
        v[j][j] -= alpha;
        beta[j] = 2.0 / u2;
        let u = v[j];
        for col in v.iter_mut().take(r).skip(j + 1) {
            let mut dot = 0.0;
            for i in j..N {
                dot += u[i] * col[i];
            }
            let f = beta[j] * dot;
            for i in j..N {
                col[i] -= f * u[i];
            }
        }
    }
    // Q e_N = H_0 H_1 … H_{r−1} e_N.
    let mut x = [0.0f64; N];
    x[N - 1] = 1.0;
    for j in (0..r).rev() {
        let u = &v[j];
        let mut dot = 0.0;
        for i in j..N {
            dot += u[i] * x[i];
        }
        let f = beta[j] * dot;
        for i in j..N {
            x[i] -= f * u[i];
        }
    }
    let len = x.iter().map(|t| t * t).sum::<f64>().sqrt();
    if !(len > 0.0 && len.is_finite()) {
        return false;
    }
    for k in 0..N {
        c[k] = x[k] / len;
    }
    true
}

/// The unit structure matrix at `p` into `out` (column-major n×m); `false` when a cable has zero
/// length there.
pub fn unit_matrix_into(frame: &Frame, p: &[f64; 3], out: &mut [f64]) -> bool {
    let n = frame.dof();
    for i in 0..frame.cables() {
        let col = &mut out[i * n..(i + 1) * n];
        let l = frame.scaled_column(i, p, col);
        if !(l > 0.0) {
            return false;
        }
        col.iter_mut().for_each(|x| *x /= l);
    }
    true
}

/// What `pose --feasible` reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FeasibleReport {
    /// Whether every required wrench is balanced within the limits (margin ≥ 0).
    pub feasible: bool,
    /// The capacity margin, newtons (signed).
    pub margin: f64,
    /// The binding facet's cables (1-based) and side.
    pub facet_cables: Vec<usize>,
    /// +1 or −1.
    pub facet_sign: i8,
    /// The unit direction in wrench space along which the required set leaves the available set
    /// first.
    pub direction: Vec<f64>,
    /// The binding (worst) required wrench, external.
    pub worst_wrench: Vec<f64>,
    /// Tensions balancing the worst wrench within the limits (least norm), or the least-residual
    /// ones when it cannot be balanced.
    pub tensions: Vec<f64>,
    /// ‖A f + w‖ of those tensions.
    pub residual: f64,
    /// Whether the LP balances every vertex of the required set within the limits (the
    /// independent check of `feasible`).
    pub lp_feasible: bool,
    /// The limits used, `[f_min, f_max]` per cable.
    pub limits: Vec<[f64; 2]>,
    /// The vertices of the required set.
    pub required_vertices: usize,
}

/// The capacity margin and the tensions for the worst required wrench at one pose, with the LP's
/// verdict over every vertex of the required set beside it.
pub fn analyze_feasible_pose(
    robot: &Robot,
    pose: &crate::kinematics::Pose,
    spec: &FeasibleSpec,
) -> Result<FeasibleReport, FeasibleError> {
    let req = Required::new(robot, pose.orientation_deg, spec)?;
    let a = crate::kinematics::structure_matrix(robot, pose)?;
    let facets = Facets::new(robot.cable_count(), robot.dof());
    Ok(report_at(&a, &facets, &req)?)
}

fn report_at(
    a: &DMatrix<f64>,
    facets: &Facets,
    req: &Required,
) -> Result<FeasibleReport, ClosureError> {
    let m = facets.margin(a.as_slice(), req);
    let t = tension_distribution(a, &m.wrench, &req.lp_limits())?;
    let lp = lp_feasible(a, req)?;
    let f = m.facet.unwrap_or(FacetId { subset: 0, sign: 1 });
    Ok(FeasibleReport {
        feasible: m.value >= 0.0,
        margin: m.value,
        facet_cables: if m.facet.is_some() {
            facets.cables(f)
        } else {
            Vec::new()
        },
        facet_sign: f.sign,
        direction: m.normal,
        worst_wrench: m.wrench,
        tensions: t.forces,
        residual: t.residual,
        lp_feasible: lp,
        limits: req.limits.clone(),
        required_vertices: req.vertices().len(),
    })
}

/// Whether the LP balances every vertex of `req` at the unit structure matrix `a` (column-major
/// n×m) within the limits: the independent test the slice's self-check and `verify` use.
pub fn lp_feasible(a: &DMatrix<f64>, req: &Required) -> Result<bool, ClosureError> {
    let lims = req.lp_limits();
    for w in req.vertices() {
        if !tension_distribution(a, &w, &lims)?.feasible {
            return Ok(false);
        }
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::builtin;

    #[test]
    fn the_normal_is_orthogonal_to_its_columns() {
        let a: Vec<f64> = (0..24)
            .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let mut c = [0.0; 6];
        assert!(facet_normal(&a, 3, &[1, 4], &mut c));
        for j in [1usize, 4] {
            let d: f64 = (0..3).map(|k| c[k] * a[j * 3 + k]).sum();
            assert!(d.abs() < 1e-14, "{d}");
        }
        let len: f64 = c[..3].iter().map(|x| x * x).sum();
        assert!((len - 1.0).abs() < 1e-14);
        // Two equal columns span no plane.
        let mut b = a.clone();
        b.copy_within(3..6, 12);
        assert!(!facet_normal(&b, 3, &[1, 4], &mut c));
    }

    #[test]
    fn a_point_mass_in_a_square_has_the_margin_of_its_zonotope() {
        // Four cables pulling a planar point toward the corners of a square from its centre:
        // unit columns (±1, ±1)/√2. With limits [0, 1] the available set is a square rotated by
        // 45°, a diamond |x| + |y| ≤ √2 whose facets are at distance 1 from the origin.
        let r = 1.0 / 2f64.sqrt();
        let a = vec![r, r, -r, r, -r, -r, r, -r];
        let req = Required::at_rest(vec![[0.0, 1.0]; 4], 2);
        let f = Facets::new(4, 2);
        let m = f.margin(&a, &req);
        assert!((m.value - 1.0).abs() < 1e-12, "{m:?}");
        // A weight of 0.5 N straight down moves −W up by 0.5: the nearest facets are those on top.
        let mut req2 = req.clone();
        req2.weight = vec![0.0, -0.5];
        let m2 = f.margin(&a, &req2);
        let expect = (2f64.sqrt() - 0.5) / 2f64.sqrt();
        assert!(
            (m2.value - expect).abs() < 1e-12,
            "{} vs {expect}",
            m2.value
        );
    }

    #[test]
    fn kntu8_is_feasible_at_its_centre_with_a_small_payload() {
        let robot = builtin("kntu8").unwrap();
        let spec = FeasibleSpec {
            force_min: Some(10.0),
            force_max: Some(500.0),
            payload: Some(10.0),
            ..FeasibleSpec::default()
        };
        let rep =
            analyze_feasible_pose(&robot, &crate::kinematics::Pose::at([0.0, 0.0, 0.0]), &spec)
                .unwrap();
        assert!(rep.feasible && rep.lp_feasible, "{rep:?}");
        assert_eq!(rep.facet_cables.len(), 5);
    }
}

#[cfg(test)]
mod shared_prefix_tests {
    use super::*;

    #[test]
    fn shared_prefix_normals_equal_one_qr_per_subset() {
        for (n, m, seed) in [(6usize, 8usize, 1u64), (6, 10, 2), (3, 5, 3), (2, 4, 4)] {
            let mut x = seed;
            let mut a: Vec<f64> = (0..n * m)
                .map(|_| {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                })
                .collect();
            // Two equal columns make every subset holding both dependent.
            a.copy_within(0..n, 2 * n);
            let f = Facets::new(m, n);
            let mut seen = Vec::new();
            f.each_normal(&a, |i, c| seen.push((i, *c)));
            let mut want = Vec::new();
            for (i, s) in f.subsets.iter().enumerate() {
                let mut c = [0.0; 6];
                if facet_normal(&a, n, s, &mut c) {
                    want.push((i, c));
                }
            }
            assert_eq!(seen, want, "n {n} m {m}");
            if n > 2 {
                assert!(want.len() < f.subsets.len());
            }
        }
    }
}
