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
//! The slice of the feasible workspace is in [`slice`](crate::feasible::compute_feasible_slice);
//! the cells it does not trace are proved feasible or infeasible throughout by interval bounds on
//! the facet functions as polynomials of the position (module `certify`), away from the boundary
//! and the effective anchors.

pub use crate::closure::FeasibleSpec;
use crate::closure::{tension_distribution, ClosureError};
use crate::error::{short, ErrorClass};
use crate::kinematics::{rotation_matrix, Frame, KinematicsError};
use crate::minors::combinations;
use crate::robot::{Robot, RobotKind};
use nalgebra::DMatrix;

mod certify;
mod slice;

pub use certify::FACET_POLY_ROUNDING;
pub use slice::{
    compute_feasible_slice, FeasibleArcLabel, FeasibleSlice, FeasibleSliceError, FeasibleStats,
    CERTIFY_DEPTH, CERTIFY_ROUNDING, DEFAULT_FEASIBLE_CELLS, FEASIBLE_CHECK_POINTS,
    MAX_FEASIBLE_CELLS, VERTEX_ON_FACET,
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
    /// +1: the side of the normal `c_S` oriented by the generalised cross product
    /// (`det[A_S | c_S] > 0`, so `c_S·a_j` has the sign of `det[A_S | a_j]`, the n×n minor;
    /// continuous in the pose); −1: the opposite side.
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
    /// column-major n×m with unit columns. Bit for bit the value [`Facets::margin_binding`]
    /// compares (the same operations).
    pub fn facet_margin(&self, a: &[f64], f: FacetId, req: &Required) -> Option<f64> {
        let s = self.subsets.get(f.subset as usize)?;
        let (plus, minus) = match self.n {
            6 => one_facet::<6>(a, s, self.m, req)?,
            3 => one_facet::<3>(a, s, self.m, req)?,
            2 => one_facet::<2>(a, s, self.m, req)?,
            _ => return None,
        };
        Some(if f.sign > 0 { plus } else { minus })
    }

    /// The capacity margin: the least `m_{S,σ}` over every facet; `a` column-major n×m with
    /// unit columns.
    pub fn margin(&self, a: &[f64], req: &Required) -> Margin {
        let n = self.n;
        let (value, facet) = self.margin_binding(a, req);
        let mut best = Margin {
            value,
            facet,
            normal: vec![0.0; n],
            wrench: vec![0.0; n],
        };
        if let Some(f) = facet {
            let mut c = [0.0; 6];
            if facet_normal(a, n, &self.subsets[f.subset as usize], &mut c) {
                for (d, ck) in best.normal.iter_mut().zip(&c) {
                    *d = f.sign as f64 * ck;
                }
                best.wrench = req.min_along(&best.normal).1;
            }
        }
        best
    }

    /// The margin's value only (the hot path of a slice).
    pub fn margin_value(&self, a: &[f64], req: &Required) -> f64 {
        self.margin_binding(a, req).0
    }

    /// The margin's value and its binding facet (the first of equal values in subset order,
    /// + before −); `(−∞, None)` when no subset is independent.
    pub fn margin_binding(&self, a: &[f64], req: &Required) -> (f64, Option<FacetId>) {
        self.margin_bindings::<1>([a], req)[0]
    }

    /// Calls `f(subset index, unit normal)` for every independent subset, in the order of
    /// [`Facets::subsets`]: the normals of [`facet_normal`], computed the same way (bit for bit)
    /// with the Householder steps of a common prefix of n−2 columns shared by the subsets that
    /// start with it, each completed by its last column in the prefix's two-dimensional
    /// orthogonal complement (see `Prefix`). A subset is dependent when a column's part
    /// orthogonal to the ones before it is below [`FACET_RANK_FRACTION`] of the largest entry of
    /// the columns so far.
    pub fn each_normal(&self, a: &[f64], mut f: impl FnMut(usize, &[f64; 6])) {
        let mut g = |i: usize, c: &[[f64; 6]; 1], live: [bool; 1]| {
            if live[0] {
                f(i, &c[0])
            }
        };
        match self.n {
            6 => self.each_normal_of::<6, 1, _>([a], &mut g),
            3 => self.each_normal_of::<3, 1, _>([a], &mut g),
            2 => self.each_normal_of::<2, 1, _>([a], &mut g),
            _ => {}
        }
    }

    /// The margins at `L` poses at once (`a[l]` the unit structure matrix of pose l): each
    /// value bit for bit [`Facets::margin_value`]'s (the same operations, lane by lane; the
    /// lanes' independent chains hide each other's latency).
    pub fn margin_values<const L: usize>(&self, a: [&[f64]; L], req: &Required) -> [f64; L] {
        self.margin_bindings::<L>(a, req).map(|x| x.0)
    }

    /// [`Facets::margin_binding`] at `L` poses at once (lanes; each lane bit for bit the
    /// single pose's answer).
    pub fn margin_bindings<const L: usize>(
        &self,
        a: [&[f64]; L],
        req: &Required,
    ) -> [(f64, Option<FacetId>); L] {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (just checked).
            return unsafe { self.margins_wide::<L>(a, req) };
        }
        self.margins_any::<L>(a, req)
    }

    /// [`Facets::margin_bindings`] for the processor the crate was compiled for.
    #[inline(always)]
    fn margins_any<const L: usize>(
        &self,
        a: [&[f64]; L],
        req: &Required,
    ) -> [(f64, Option<FacetId>); L] {
        match self.n {
            6 => self.margins_of::<6, L>(a, req),
            3 => self.margins_of::<3, L>(a, req),
            2 => self.margins_of::<2, L>(a, req),
            _ => [(f64::NEG_INFINITY, None); L],
        }
    }

    /// [`Facets::margin_bindings`] compiled for AVX2: the lanes' loops four numbers wide. The
    /// same operations in the same order (no fused multiply-adds, nothing reassociated), so the
    /// same bits as [`Facets::margins_any`]: the output does not depend on the processor.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn margins_wide<const L: usize>(
        &self,
        a: [&[f64]; L],
        req: &Required,
    ) -> [(f64, Option<FacetId>); L] {
        self.margins_any::<L>(a, req)
    }

    /// Every facet function at `L` poses through [`Projection`]s of the shared prefixes: per
    /// lane the least value and where it is attained.
    #[inline(always)]
    fn margins_of<const N: usize, const L: usize>(
        &self,
        a: [&[f64]; L],
        req: &Required,
    ) -> [(f64, Option<FacetId>); L] {
        let mut best = [(f64::INFINITY, None::<FacetId>); L];
        let Some(at) = lane_columns::<N, L>(a, self.m) else {
            return [(f64::NEG_INFINITY, None); L];
        };
        let mut proj = Projection::<L>::new(self.m, req);
        proj.column_sizes(|j| at[j]);
        self.each_prefix_of::<N, L, _>(&at, &mut |first, cols, qr| {
            if !(0..L).any(|l| qr.prefix_live(l)) {
                return;
            }
            proj.project(qr, |j| at[j], cols, req);
            let start = if N == 2 { 0 } else { cols[N - 3] + 1 };
            for c in start..self.m {
                let (plus, minus, live) = proj.sides(qr, c, req);
                let idx = (first + c - start) as u32;
                for l in 0..L {
                    if !live[l] {
                        continue;
                    }
                    let b = &mut best[l];
                    if plus[l] < b.0 || b.1.is_none() {
                        *b = (
                            plus[l],
                            Some(FacetId {
                                subset: idx,
                                sign: 1,
                            }),
                        );
                    }
                    if minus[l] < b.0 {
                        *b = (
                            minus[l],
                            Some(FacetId {
                                subset: idx,
                                sign: -1,
                            }),
                        );
                    }
                }
            }
        });
        best.map(|(v, f)| {
            if f.is_some() {
                (v, f)
            } else {
                (f64::NEG_INFINITY, None)
            }
        })
    }

    /// Every subset's normals at `L` poses (lanes); `f(index, normals, live)`, a lane's normal
    /// meaningful only where it is live (its subset independent at that pose).
    fn each_normal_of<const N: usize, const L: usize, F>(&self, a: [&[f64]; L], f: &mut F)
    where
        F: FnMut(usize, &[[f64; 6]; L], [bool; L]),
    {
        let m = self.m;
        let Some(at) = lane_columns::<N, L>(a, m) else {
            return;
        };
        self.each_prefix_of::<N, L, _>(&at, &mut |first, cols, qr| {
            let start = if N == 2 { 0 } else { cols[N - 3] + 1 };
            for (c, col) in at.iter().enumerate().take(m).skip(start) {
                let mut out = [[0.0f64; 6]; L];
                let live = qr.normal(col, &mut out);
                if live.iter().any(|&x| x) {
                    f(first + c - start, &out, live);
                }
            }
        });
    }

    /// Every prefix of n−2 columns (lexicographic) that is independent in some lane, QR'd and
    /// completed: `f(index of its first subset, its columns, the QR)`; its subsets are the
    /// prefix followed by each later column, in order.
    #[inline(always)]
    fn each_prefix_of<const N: usize, const L: usize, F>(&self, at: &[Lanes<N, L>], f: &mut F)
    where
        F: FnMut(usize, &[usize], &Prefix<N, L>),
    {
        let (r, p, m) = (N - 1, N - 2, self.m);
        if m < r || at.len() < m {
            return;
        }
        // Completions of a prefix that ends at column c on level k (for the subset index).
        let completions = |c: usize, k: usize| binomial(m - c - 1, r - k - 1);
        let mut qr = Prefix::<N, L>::new();
        let mut cols = [0usize; N];
        let mut idx = 0usize;
        let mut level = 0usize;
        loop {
            if level == p {
                qr.complete();
                let first = if p == 0 { 0 } else { cols[p - 1] + 1 };
                f(idx, &cols[..p], &qr);
                idx += m - first;
                if level == 0 {
                    return;
                }
                level -= 1;
                cols[level] += 1;
                continue;
            }
            let c = cols[level];
            if c + (r - level) > m {
                if level == 0 {
                    return;
                }
                level -= 1;
                cols[level] += 1;
                continue;
            }
            if !qr.push(level, &at[c]) {
                // Every subset through this prefix is dependent (at every pose).
                idx += completions(c, level);
                cols[level] += 1;
                continue;
            }
            level += 1;
            if level < p {
                cols[level] = c + 1;
            }
        }
    }
}

/// One prefix's complement seen by every column and required wrench, at `L` poses (lanes):
/// `q_a·a_j`, `q_b·a_j` (zero for the prefix's own columns), and the same for the listed
/// wrenches and the weight. A subset's facet functions are then sums over a few numbers: with
/// `(α, β)` its last column's pair, `c_S·v = s (α q_b·v − β q_a·v) / |(α, β)|` for any v. Every
/// operation is done lane by lane in the same order, so a lane's numbers do not depend on the
/// others (and `L = 1` gives the same bits as any lane of a wider call).
struct Projection<const L: usize> {
    pa: Vec<[f64; L]>,
    pb: Vec<[f64; L]>,
    /// The columns not in the prefix, in order.
    others: Vec<usize>,
    /// Each column's largest entry.
    size: Vec<[f64; L]>,
    wa: Vec<[f64; L]>,
    wb: Vec<[f64; L]>,
    ga: [f64; L],
    gb: [f64; L],
    /// The wrench box's components with a nonzero range.
    boxed: Vec<usize>,
}

/// The larger of two numbers that are not NaN (one comparison, no NaN handling: a lane whose
/// numbers are NaN is dead and its result discarded).
#[inline(always)]
fn larger(x: f64, y: f64) -> f64 {
    if x > y {
        x
    } else {
        y
    }
}

/// The smaller of two numbers that are not NaN (see [`larger`]).
#[inline(always)]
fn smaller(x: f64, y: f64) -> f64 {
    if x < y {
        x
    } else {
        y
    }
}

// Lane-by-lane loops index several arrays at once: plainer with indices.
#[allow(clippy::needless_range_loop)]
impl<const L: usize> Projection<L> {
    fn new(m: usize, req: &Required) -> Projection<L> {
        let mut p = Projection {
            pa: Vec::new(),
            pb: Vec::new(),
            others: Vec::new(),
            size: Vec::new(),
            wa: Vec::new(),
            wb: Vec::new(),
            ga: [0.0; L],
            gb: [0.0; L],
            boxed: Vec::new(),
        };
        p.reset(m, req);
        p
    }

    /// Sizes the buffers for m columns and `req` (no allocation once they are large enough).
    fn reset(&mut self, m: usize, req: &Required) {
        let k = req.points.len();
        self.pa.resize(m, [0.0; L]);
        self.pb.resize(m, [0.0; L]);
        self.size.resize(m, [0.0; L]);
        self.wa.resize(k, [0.0; L]);
        self.wb.resize(k, [0.0; L]);
        self.boxed.clear();
        self.boxed
            .extend((0..req.range.len()).filter(|&k| req.range[k] != [0.0, 0.0]));
    }

    /// Each column's largest entry, per lane (the scale of the rank tests).
    #[inline(always)]
    fn column_sizes<const N: usize>(&mut self, col: impl Fn(usize) -> Lanes<N, L>) {
        for (j, size) in self.size.iter_mut().enumerate() {
            *size = [0.0; L];
            for row in &col(j) {
                for l in 0..L {
                    size[l] = size[l].max(row[l].abs());
                }
            }
        }
    }

    /// Projects the prefix `cols` (QR'd and completed in `qr`) in every lane; `col(j)` column
    /// j lane by lane.
    #[inline(always)]
    fn project<const N: usize>(
        &mut self,
        qr: &Prefix<N, L>,
        col: impl Fn(usize) -> Lanes<N, L>,
        cols: &[usize],
        req: &Required,
    ) {
        #[inline(always)]
        fn dots<const N: usize, const L: usize>(
            qr: &Prefix<N, L>,
            v: &Lanes<N, L>,
        ) -> ([f64; L], [f64; L]) {
            let (mut x, mut y) = ([0.0; L], [0.0; L]);
            for i in 0..N {
                for l in 0..L {
                    x[l] += qr.qa[i][l] * v[i][l];
                    y[l] += qr.qb[i][l] * v[i][l];
                }
            }
            (x, y)
        }
        self.others.clear();
        for j in 0..self.pa.len() {
            if cols.contains(&j) {
                continue;
            }
            self.others.push(j);
            (self.pa[j], self.pb[j]) = dots(qr, &col(j));
        }
        let spread = |w: &[f64]| -> Lanes<N, L> { std::array::from_fn(|i| [w[i]; L]) };
        for (k, w) in req.points.iter().enumerate() {
            (self.wa[k], self.wb[k]) = dots(qr, &spread(w));
        }
        (self.ga, self.gb) = dots(qr, &spread(&req.weight));
    }

    /// `(m_{S,+}, m_{S,−})` of the prefix and column `c` (not in it) in every lane (see the
    /// module docs), and whether the lane is live: its prefix independent and `c` independent
    /// of it (the test of [`Prefix::normal`], on the same numbers); a dead lane's values are
    /// meaningless.
    #[inline(always)]
    fn sides<const N: usize>(
        &self,
        qr: &Prefix<N, L>,
        c: usize,
        req: &Required,
    ) -> ([f64; L], [f64; L], [bool; L]) {
        let p = N - 2;
        let mut live = [false; L];
        let (al, be) = (self.pa[c], self.pb[c]);
        let mut s = [0.0; L];
        for l in 0..L {
            let bg = if p == 0 { 0.0 } else { qr.big[p - 1][l] }.max(self.size[c][l]);
            let norm = (al[l] * al[l] + be[l] * be[l]).sqrt();
            live[l] = qr.prefix_live(l) && norm > FACET_RANK_FRACTION * bg;
            s[l] = if p == 0 { 1.0 } else { qr.orient[p - 1][l] } / norm;
        }
        let along = |x: &[f64; L], y: &[f64; L]| {
            let mut t = [0.0; L];
            for l in 0..L {
                t[l] = s[l] * (al[l] * y[l] - be[l] * x[l]);
            }
            t
        };
        let (mut hp, mut hm) = ([0.0; L], [0.0; L]);
        for &j in &self.others {
            if j == c {
                continue; // c_S·a_j = 0 for j in S
            }
            let lim = req.limits[j];
            // Branch-free (f_min ≤ f_max): t f_max ≥ t f_min exactly when t ≥ 0.
            let t = along(&self.pa[j], &self.pb[j]);
            for l in 0..L {
                let (x, y) = (t[l] * lim[0], t[l] * lim[1]);
                hp[l] += larger(x, y);
                hm[l] -= smaller(x, y);
            }
        }
        let (mut lo, mut hi) = ([f64::INFINITY; L], [f64::NEG_INFINITY; L]);
        for (x, y) in self.wa.iter().zip(&self.wb) {
            let v = along(x, y);
            for l in 0..L {
                lo[l] = smaller(lo[l], v[l]);
                hi[l] = larger(hi[l], v[l]);
            }
        }
        let g = along(&self.ga, &self.gb);
        for l in 0..L {
            lo[l] += g[l];
            hi[l] += g[l];
        }
        for &k in &self.boxed {
            let ck = along(&qr.qa[k], &qr.qb[k]);
            let r = req.range[k];
            for l in 0..L {
                let (x, y) = (ck[l] * r[0], ck[l] * r[1]);
                lo[l] += smaller(x, y);
                hi[l] += larger(x, y);
            }
        }
        // σ = +: h_Z(c) + min c·w; σ = −: h_Z(−c) + min (−c)·w = h_Z(−c) − max c·w.
        let (mut plus, mut minus) = ([0.0; L], [0.0; L]);
        for l in 0..L {
            plus[l] = hp[l] + lo[l];
            minus[l] = hm[l] - hi[l];
        }
        (plus, minus, live)
    }
}

/// One facet's `(m_{S,+}, m_{S,−})` by the operations of [`Facets::margin_binding`].
fn one_facet<const N: usize>(
    a: &[f64],
    s: &[usize],
    m: usize,
    req: &Required,
) -> Option<(f64, f64)> {
    if s.len() + 1 != N || a.len() < N * m || s.iter().any(|&k| k >= m) {
        return None;
    }
    let mut qr = Prefix::<N, 1>::new();
    for (level, &k) in s[..N - 2].iter().enumerate() {
        if !qr.push(level, &one_lane::<N>(a, k)) {
            return None;
        }
    }
    qr.complete();
    // One buffer a thread (root finding calls this thousands of times a slice).
    thread_local! {
        static SCRATCH: std::cell::RefCell<Option<Projection<1>>> = const { std::cell::RefCell::new(None) };
    }
    SCRATCH.with(|cell| {
        let mut slot = cell.borrow_mut();
        let proj = slot.get_or_insert_with(|| Projection::new(m, req));
        proj.reset(m, req);
        let col = |k: usize| one_lane::<N>(a, k);
        proj.column_sizes(col);
        proj.project(&qr, col, &s[..N - 2], req);
        let (plus, minus, live) = proj.sides(&qr, s[N - 2], req);
        live[0].then_some((plus[0], minus[0]))
    })
}

/// A column at `L` poses, `[row][lane]`.
type Lanes<const N: usize, const L: usize> = [[f64; L]; N];

/// The columns of `L` column-major n×m matrices lane by lane (`[column][row][lane]`), so that
/// every lane loop reads consecutive numbers; `None` when a matrix has fewer than n·m numbers.
#[inline(always)]
fn lane_columns<const N: usize, const L: usize>(
    a: [&[f64]; L],
    m: usize,
) -> Option<Vec<Lanes<N, L>>> {
    if a.iter().any(|x| x.len() < N * m) {
        return None;
    }
    let columns = (0..m)
        .map(|j| {
            let mut c = [[0.0; L]; N];
            for (i, row) in c.iter_mut().enumerate() {
                for l in 0..L {
                    row[l] = a[l][j * N + i];
                }
            }
            c
        })
        .collect();
    Some(columns)
}

/// One column of one matrix as a one-lane column.
fn one_lane<const N: usize>(a: &[f64], k: usize) -> Lanes<N, 1> {
    std::array::from_fn(|i| [a[k * N + i]])
}

/// C(n, k).
fn binomial(n: usize, k: usize) -> usize {
    if k > n {
        return 0;
    }
    (0..k).fold(1usize, |acc, i| acc * (n - i) / (i + 1))
}

/// The Householder QR of a prefix of n−2 columns (pushed one level at a time), and the
/// orthonormal pair `q_a, q_b` (the last two columns of its Q) spanning the prefix's orthogonal
/// complement, at `L` poses at once (lanes; every operation is done lane by lane in the same
/// order, so a lane's numbers do not depend on the others). A subset's normal is then the unit
/// vector of that plane orthogonal to its last column x: with `(α, β) = (q_a·x, q_b·x)`,
/// `c = s (−β q_a + α q_b) / |(α, β)|`. The sign `s` makes `det[A_S | c] > 0` (the generalised
/// cross product's orientation): `Qᵀ[A_S | c]` is block triangular with the prefix's R
/// (diagonal α_j) and a 2×2 block of determinant `s |(α, β)|`, and `det Q = (−1)^{n−2}`, so
/// `s = sign Π_j (−α_j)`.
struct Prefix<const N: usize, const L: usize> {
    /// Householder vectors (rows before the level zero), `u[level][row][lane]`.
    u: [[[f64; L]; N]; N],
    beta: [[f64; L]; N],
    /// The largest entry of the columns through each level.
    big: [[f64; L]; N],
    /// `sign Π_{j ≤ level} (−α_j)`.
    orient: [[f64; L]; N],
    /// Whether the columns through each level are independent, per lane.
    live: [[bool; L]; N],
    /// The orthogonal complement of the prefix's first n−3 columns, three orthonormal vectors
    /// `Q e_{n−3+k}` (`basis[k][row][lane]`): shared by every prefix that differs only in its
    /// last column, which is then reflected in these three coordinates only.
    basis: [[[f64; L]; N]; 3],
    /// The last column's Householder vector and factor in the basis's coordinates.
    w: [[f64; L]; 3],
    wbeta: [f64; L],
    qa: [[f64; L]; N],
    qb: [[f64; L]; N],
}

// Lane-by-lane loops index several arrays at once: plainer with indices.
#[allow(clippy::needless_range_loop)]
impl<const N: usize, const L: usize> Prefix<N, L> {
    fn new() -> Self {
        Prefix {
            u: [[[0.0; L]; N]; N],
            beta: [[0.0; L]; N],
            big: [[0.0; L]; N],
            orient: [[1.0; L]; N],
            live: [[true; L]; N],
            basis: {
                // With n = 3 the prefix is one column and the basis the identity.
                let mut b = [[[0.0; L]; N]; 3];
                for (k, bk) in b.iter_mut().enumerate() {
                    if k < N {
                        bk[k] = [1.0; L];
                    }
                }
                b
            },
            w: [[0.0; L]; 3],
            wbeta: [0.0; L],
            qa: [[0.0; L]; N],
            qb: [[0.0; L]; N],
        }
    }

    /// Whether lane `l`'s n−2 prefix columns are independent.
    #[inline(always)]
    fn prefix_live(&self, l: usize) -> bool {
        N < 3 || self.live[N - 3][l]
    }

    /// `x ← H_j x`. The vector's rows before j are zero, so the loops run over every row
    /// (unrolled by the compiler); those rows add zeros to the dot product and leave x's rows
    /// as they are.
    #[inline(always)]
    fn reflect(&self, j: usize, x: &mut [[f64; L]; N]) {
        let u = &self.u[j];
        let mut dot = [0.0f64; L];
        for i in 0..N {
            for l in 0..L {
                dot[l] += u[i][l] * x[i][l];
            }
        }
        let mut g = [0.0f64; L];
        for l in 0..L {
            g[l] = self.beta[j][l] * dot[l];
        }
        for i in 0..N {
            for l in 0..L {
                x[i][l] -= g[l] * u[i][l];
            }
        }
    }

    /// Takes `cols[l]` as lane l's prefix column `level` (levels before it already pushed);
    /// `false` when it is dependent on them in every lane. The last prefix column (level
    /// n−3) is reflected in the coordinates of [`Prefix::basis`] (three dot products and a
    /// 3-vector reflection instead of n−3 reflections of n-vectors); the levels before it are
    /// Householder steps, and the one before the last also builds the basis.
    #[inline(always)]
    fn push(&mut self, level: usize, cols: &Lanes<N, L>) -> bool {
        let last = N >= 3 && level == N - 3;
        let mut bg = [0.0f64; L];
        for l in 0..L {
            if level > 0 {
                bg[l] = self.big[level - 1][l];
            }
            for i in 0..N {
                bg[l] = bg[l].max(cols[i][l].abs());
            }
        }
        // The column's coordinates from row `level` on: of Qᵀx, or in the basis (last level).
        let mut x = [[0.0f64; L]; N];
        if last {
            for k in 0..3 {
                for i in 0..N {
                    for l in 0..L {
                        x[level + k][l] += self.basis[k][i][l] * cols[i][l];
                    }
                }
            }
        } else {
            x = *cols;
            for j in 0..level {
                self.reflect(j, &mut x);
            }
        }
        let mut norm2 = [0.0f64; L];
        for row in &x[level..] {
            for l in 0..L {
                norm2[l] += row[l] * row[l];
            }
        }
        let mut any = false;
        let mut h = [[0.0f64; L]; N];
        h[level..].copy_from_slice(&x[level..]);
        for l in 0..L {
            let norm = norm2[l].sqrt();
            let before = level == 0 || self.live[level - 1][l];
            let live = before && norm > FACET_RANK_FRACTION * bg[l];
            self.live[level][l] = live;
            any |= live;
            let alpha = if x[level][l] > 0.0 { -norm } else { norm };
            // |u|² = |x|² − 2 α x_j + α² with u = x − α e_j.
            let u2 = norm2[l] - 2.0 * alpha * x[level][l] + alpha * alpha;
            h[level][l] -= alpha;
            self.beta[level][l] = 2.0 / u2;
            self.big[level][l] = bg[l];
            let o = if level == 0 {
                1.0
            } else {
                self.orient[level - 1][l]
            };
            self.orient[level][l] = if alpha < 0.0 { o } else { -o };
        }
        if last {
            self.w.copy_from_slice(&h[level..level + 3]);
            self.wbeta = self.beta[level];
        } else {
            self.u[level] = h;
            if N >= 4 && level == N - 4 {
                // The basis Q e_{n−3+k}, k = 0, 1, 2, of the complement of the columns so far.
                for k in 0..3 {
                    let mut e = [[0.0f64; L]; N];
                    e[level + 1 + k] = [1.0; L];
                    for j in (0..=level).rev() {
                        self.reflect(j, &mut e);
                    }
                    self.basis[k] = e;
                }
            }
        }
        any
    }

    /// The complement's pair `q_a = Q e_{n−2}`, `q_b = Q e_{n−1}` once n−2 columns are pushed:
    /// the basis times the last reflection's columns 1 and 2.
    #[inline(always)]
    fn complete(&mut self) {
        if N < 3 {
            self.qa = [[0.0; L]; N];
            self.qb = [[0.0; L]; N];
            self.qa[0] = [1.0; L];
            self.qb[N - 1] = [1.0; L];
            return;
        }
        // H e_k = e_k − β w w_k in the basis's coordinates.
        let mut ha = [[0.0f64; L]; 3];
        let mut hb = [[0.0f64; L]; 3];
        for k in 0..3 {
            for l in 0..L {
                let g = self.wbeta[l] * self.w[k][l];
                ha[k][l] = -g * self.w[1][l];
                hb[k][l] = -g * self.w[2][l];
            }
        }
        for l in 0..L {
            ha[1][l] += 1.0;
            hb[2][l] += 1.0;
        }
        let mut qa = [[0.0f64; L]; N];
        let mut qb = [[0.0f64; L]; N];
        for k in 0..3 {
            for i in 0..N {
                for l in 0..L {
                    qa[i][l] += self.basis[k][i][l] * ha[k][l];
                    qb[i][l] += self.basis[k][i][l] * hb[k][l];
                }
            }
        }
        self.qa = qa;
        self.qb = qb;
    }

    /// The unit normals of the prefix and `cols[l]`, per lane; a lane is live when its
    /// prefix and column are independent.
    fn normal(&self, cols: &Lanes<N, L>, out: &mut [[f64; 6]; L]) -> [bool; L] {
        let p = N - 2;
        let mut live = [true; L];
        let mut bg = [0.0f64; L];
        let mut al = [0.0f64; L];
        let mut be = [0.0f64; L];
        for l in 0..L {
            if p > 0 {
                bg[l] = self.big[p - 1][l];
            }
        }
        for i in 0..N {
            for l in 0..L {
                let x = cols[i][l];
                bg[l] = bg[l].max(x.abs());
                al[l] += self.qa[i][l] * x;
                be[l] += self.qb[i][l] * x;
            }
        }
        for l in 0..L {
            let norm = (al[l] * al[l] + be[l] * be[l]).sqrt();
            let before = p == 0 || self.live[p - 1][l];
            let o = if p == 0 { 1.0 } else { self.orient[p - 1][l] };
            let s = o / norm;
            for i in 0..N {
                out[l][i] = s * (al[l] * self.qb[i][l] - be[l] * self.qa[i][l]);
            }
            live[l] = before
                && norm > FACET_RANK_FRACTION * bg[l]
                && out[l][..N].iter().all(|v| v.is_finite());
        }
        live
    }
}

/// The unit normal `c` of the hyperplane spanned by the columns `s` (n−1 of them) of the
/// column-major n×m matrix `a`, oriented so that `det[A_S | c] > 0`: the Householder QR of the
/// first n−2 columns, completed in its orthogonal complement by the last (see `Prefix`).
/// `false` when the columns are dependent (a column's part orthogonal to the ones before it
/// below [`FACET_RANK_FRACTION`] of the largest entry).
pub fn facet_normal(a: &[f64], n: usize, s: &[usize], c: &mut [f64; 6]) -> bool {
    debug_assert_eq!(s.len() + 1, n);
    match n {
        6 => normal_of::<6>(a, s, c),
        3 => normal_of::<3>(a, s, c),
        2 => normal_of::<2>(a, s, c),
        _ => false,
    }
}

/// [`facet_normal`] for n = N (sizes known to the compiler).
fn normal_of<const N: usize>(a: &[f64], s: &[usize], c: &mut [f64; 6]) -> bool {
    if s.len() + 1 != N || s.iter().any(|&k| (k + 1) * N > a.len()) {
        return false;
    }
    let column = |k: usize| one_lane::<N>(a, k);
    let mut qr = Prefix::<N, 1>::new();
    for (level, &k) in s[..N - 2].iter().enumerate() {
        if !qr.push(level, &column(k)) {
            return false;
        }
    }
    qr.complete();
    let mut out = [[0.0f64; 6]; 1];
    let live = qr.normal(&column(s[N - 2]), &mut out);
    *c = out[0];
    live[0]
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
    fn the_normal_is_oriented_by_the_generalised_cross_product() {
        // det[A_S | c] > 0 and c ⟂ A_S for every independent subset, n = 6, 3 and 2.
        for (n, m) in [(6usize, 8usize), (3, 5), (2, 4)] {
            let mut x = 7u64 + n as u64;
            let a: Vec<f64> = (0..n * m)
                .map(|_| {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                })
                .collect();
            let f = Facets::new(m, n);
            let mut count = 0;
            f.each_normal(&a, |i, c| {
                count += 1;
                let s = &f.subsets[i];
                let mut d = DMatrix::<f64>::zeros(n, n);
                for (j, &k) in s.iter().enumerate() {
                    for r in 0..n {
                        d[(r, j)] = a[k * n + r];
                    }
                    let dot: f64 = (0..n).map(|r| c[r] * a[k * n + r]).sum();
                    assert!(dot.abs() < 1e-13, "n {n} subset {s:?}: {dot}");
                }
                for r in 0..n {
                    d[(r, n - 1)] = c[r];
                }
                assert!(d.determinant() > 0.0, "n {n} subset {s:?}");
            });
            assert_eq!(count, f.subsets.len(), "n {n}");
        }
    }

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
    fn lanes_give_each_pose_its_own_margin_bit_for_bit() {
        // Four poses at once, one of them with two equal columns (dependent subsets there only).
        let robot = crate::robot::builtin("kntu8").unwrap();
        let spec = FeasibleSpec {
            force_min: Some(10.0),
            force_max: Some(500.0),
            payload: Some(10.0),
            wrench_box: Some(vec![[-1.0, 1.0]; 6]),
            ..FeasibleSpec::default()
        };
        let req = Required::new(&robot, [10.0, -5.0, 20.0], &spec).unwrap();
        let frame = Frame::new(&robot, [10.0, -5.0, 20.0]);
        let f = Facets::new(8, 6);
        let mut mats: Vec<Vec<f64>> = [
            [0.05, 0.02, -0.05],
            [-0.3, 0.1, 0.2],
            [0.0; 3],
            [0.4, -0.4, 0.0],
        ]
        .iter()
        .map(|p| {
            let mut a = vec![0.0; 48];
            assert!(unit_matrix_into(&frame, p, &mut a));
            a
        })
        .collect();
        mats[2].copy_within(0..6, 18);
        let lanes = f.margin_values(
            [&mats[0][..], &mats[1][..], &mats[2][..], &mats[3][..]],
            &req,
        );
        for (k, a) in mats.iter().enumerate() {
            assert_eq!(
                lanes[k].to_bits(),
                f.margin_value(a, &req).to_bits(),
                "pose {k}"
            );
            assert_eq!(
                lanes[k].to_bits(),
                f.margin_values([&a[..]], &req)[0].to_bits()
            );
        }
    }

    #[test]
    fn the_avx2_margins_have_the_portable_margins_bits() {
        // The output must not depend on the processor: the AVX2 build of the margin kernel and
        // the portable one give the same values and facets, lane by lane, for 6-DOF and planar
        // robots with boxes, payloads and a dependent pair of columns.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            for (name, deg, n) in [
                ("kntu8", [10.0, -5.0, 20.0], 6),
                ("kntu-planar", [0.0, 0.0, 15.0], 3),
            ] {
                let robot = crate::robot::builtin(name).unwrap();
                let spec = FeasibleSpec {
                    force_min: Some(3.0),
                    force_max: Some(400.0),
                    payload: Some(4.0),
                    com: Some([0.01, -0.02, 0.03]),
                    wrench_box: Some(vec![[-1.0, 2.0]; n]),
                    ..FeasibleSpec::default()
                };
                let req = Required::new(&robot, deg, &spec).unwrap();
                let frame = Frame::new(&robot, deg);
                let m = robot.cable_count();
                let f = Facets::new(m, n);
                let mut poses = Vec::new();
                for k in 0..40 {
                    let t = k as f64;
                    poses.push([
                        0.4 * (0.7 * t).sin(),
                        0.4 * (1.3 * t).cos(),
                        0.1 * (0.3 * t).sin(),
                    ]);
                }
                for (k, chunk) in poses.chunks_exact(4).enumerate() {
                    let mut mats: Vec<Vec<f64>> = chunk
                        .iter()
                        .map(|p| {
                            let mut a = vec![0.0; n * m];
                            assert!(unit_matrix_into(&frame, p, &mut a));
                            a
                        })
                        .collect();
                    if k == 3 {
                        mats[1].copy_within(0..n, n);
                    }
                    let a = [&mats[0][..], &mats[1][..], &mats[2][..], &mats[3][..]];
                    // SAFETY: the processor has AVX2 (checked above).
                    let wide = unsafe { f.margins_wide::<4>(a, &req) };
                    let any = f.margins_any::<4>(a, &req);
                    for l in 0..4 {
                        assert_eq!(wide[l].0.to_bits(), any[l].0.to_bits(), "{name} {k} {l}");
                        assert_eq!(wide[l].1, any[l].1, "{name} {k} {l}");
                    }
                }
            }
        }
    }

    #[test]
    fn projected_facet_functions_equal_the_zonotope_formula() {
        // Every facet function, from the prefix projections, against the normal and the
        // vertices of W enumerated (h_Z(σc) over the columns, min σc·w over W's corners).
        let robot = crate::robot::builtin("kntu8").unwrap();
        let spec = FeasibleSpec {
            force_min: Some(5.0),
            force_max: Some(300.0),
            payload: Some(3.0),
            com: Some([0.01, -0.02, 0.03]),
            wrenches: vec![
                vec![1.0, 0.0, 0.0, 0.0, 0.2, 0.0],
                vec![0.0, -2.0, 1.0, 0.1, 0.0, 0.0],
            ],
            wrench_box: Some(vec![
                [-1.0, 2.0],
                [0.0, 0.0],
                [-0.5, 0.5],
                [0.0, 0.0],
                [-0.1, 0.1],
                [0.0, 0.3],
            ]),
            ..FeasibleSpec::default()
        };
        let deg = [5.0, 10.0, -15.0];
        let req = Required::new(&robot, deg, &spec).unwrap();
        let corners = req.vertices();
        let frame = Frame::new(&robot, deg);
        let f = Facets::new(8, 6);
        let mut a = vec![0.0; 48];
        for p in [[0.05, 0.02, -0.05], [-0.2, 0.15, 0.1], [0.3, -0.3, -0.2]] {
            assert!(unit_matrix_into(&frame, &p, &mut a));
            let (least, _) = f.margin_binding(&a, &req);
            let mut want_least = f64::INFINITY;
            for (i, s) in f.subsets.iter().enumerate() {
                let mut c = [0.0; 6];
                if !facet_normal(&a, 6, s, &mut c) {
                    continue;
                }
                for sign in [1i8, -1] {
                    let d: Vec<f64> = c[..6].iter().map(|x| sign as f64 * x).collect();
                    let mut h = 0.0;
                    for (j, col) in a.chunks_exact(6).enumerate() {
                        let t: f64 = col.iter().zip(&d).map(|(x, y)| x * y).sum();
                        h += (t * req.limits[j][0]).max(t * req.limits[j][1]);
                    }
                    let w = corners
                        .iter()
                        .map(|w| w.iter().zip(&d).map(|(x, y)| x * y).sum::<f64>())
                        .fold(f64::INFINITY, f64::min);
                    let want = h + w;
                    let got = f
                        .facet_margin(
                            &a,
                            FacetId {
                                subset: i as u32,
                                sign,
                            },
                            &req,
                        )
                        .unwrap();
                    assert!(
                        (got - want).abs() < 1e-10 * 300.0,
                        "{s:?} {sign}: {got} vs {want}"
                    );
                    want_least = want_least.min(want);
                }
            }
            assert!((least - want_least).abs() < 1e-10 * 300.0);
        }
    }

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
