//! Certification of one tetrahedron: which surfaces keep one sign on it (proved by their
//! Bernstein coefficients), and whether membership can change inside it at all.
//!
//! Each surface certified on the parent keeps its sign on the children (they lie inside it);
//! the others are certified afresh. Membership depends only on the signs of the surfaces that
//! appear in some still-possible sub-robot (one whose certified terms do not already disagree),
//! the set `Z`; it is tabulated over all `2^|Z|` sign patterns (for `|Z|` ≤ [`MAX_UNDECIDED`]).
//! A sub-robot impossible on a tetrahedron is impossible on its children: they skip it.
//!
//! A sub-robot closed with one sign is left out of the table where two of its terms (one
//! undecided surface each) can never have their needed signs together in the tetrahedron: some
//! convex combination of the two, each times its needed sign, has every Bernstein coefficient
//! negative beyond the rounding bounds ([`never_together_signed`]). The patterns treat the surfaces as
//! independent, and two that run close together (as where cables nearly share an anchor) are
//! not: without this their tetrahedra refine further (kntu8 at 1e-3 of the diagonal: 25 880
//! tetrahedra instead of 29 998).
//!
//! **Guaranteed**: a tetrahedron is declared uniformly inside (outside) only when every sign
//! pattern of `Z` gives inside (outside), so no point of it, however thin the feature, is
//! otherwise; a surface is *relevant* when flipping its sign flips membership for some pattern.
//! **Not guaranteed**: that every pattern occurs in the tetrahedron (a relevant surface may
//! bound nothing there; later rules tell).

use super::bernstein::{sign_of_coefficients, Tensor};
use super::surfaces::Surfaces;

/// Most undecided surfaces for which the exact test that proper sub-robot regions cover every
/// sign pattern is run (`2^20` patterns, 64 at a time); beyond it such a tetrahedron is not
/// certified and is refined. (Membership and relevance need no enumeration: along a line where
/// two cables are collinear, kntu8's x = y on its anchor plane, fifteen minors vanish
/// together.)
pub(super) const MAX_UNDECIDED: usize = 20;

/// A sub-robot reduced to a tetrahedron: its terms' certified signs folded in.
#[derive(Debug, Clone)]
struct Reduced {
    /// The terms whose factors are all certified all have this sign (0: no such term).
    fixed: i8,
    /// The other terms, in [`Scratch::open`]: constant sign and the bits (in `Z`) of their
    /// undecided factors.
    open: std::ops::Range<usize>,
}

/// Buffers [`classify`] reuses from one tetrahedron to the next (their contents are only
/// meaningful during a call).
#[derive(Debug, Clone, Default)]
pub(super) struct Scratch {
    /// The Bernstein coefficients of each surface left undecided.
    bern: Vec<(u16, [f64; 20])>,
    /// Per surface, its position in `Z` (`u16::MAX`: not in it); reset after each call.
    slot: Vec<u16>,
    /// The open terms of every reduced sub-robot, one after another.
    open: Vec<(i8, u64)>,
    /// The sub-robots still possible.
    reduced: Vec<Reduced>,
    /// The one-surface terms [`excluded_by_a_pair`] compares.
    pairs: Vec<(usize, f64, f64)>,
}

/// What certification found in a tetrahedron.
#[derive(Debug, Clone)]
pub(super) enum Class {
    /// Every point is inside (`true`) or outside.
    Uniform(bool),
    /// Not certified: too many undecided surfaces for the exact covering test (or more than 63:
    /// membership by direct evaluation).
    Unknown(Local),
    /// Membership depends on the surfaces of `local`.
    Surface(Local),
}

/// The sign surface `i` keeps on the tetrahedron `v` as its Bernstein coefficients prove it
/// (0: undecided), with those coefficients.
pub(super) fn certified_sign(s: &Surfaces, i: usize, v: &[[f64; 3]; 4]) -> (i8, [f64; 20]) {
    let t: &Tensor = &s.tensors[i];
    let b = t.cubic(v);
    (sign_of_coefficients(&b, t.error()), b)
}

/// Membership in one tetrahedron as a function of its undecided surfaces: a pattern (bit i set
/// when `z[i]` is negative) is inside when it solves one of `systems`, each a sub-robot closed
/// with one sign of its terms, reduced to parity equations over GF(2).
#[derive(Debug, Clone)]
pub(super) struct Local {
    /// The undecided surfaces membership depends on.
    pub z: Vec<u16>,
    /// Per closing sub-robot and sign: rows `(mask, rhs)` meaning `parity(mask & x) = rhs`.
    systems: Vec<Vec<(u64, bool)>>,
    /// For direct evaluation (more than 63 undecided surfaces): every surface's certified sign.
    direct: Vec<i8>,
    /// The bits of `z` some system involves (membership reads no other sign).
    involved: u64,
    /// The surfaces of `z` whose sign may flip membership (those some system involves; a
    /// superset of the exact set).
    pub relevant: Vec<u16>,
    /// The Bernstein coefficients on the tetrahedron of each surface of `z`.
    pub bernstein: Vec<[f64; 20]>,
    /// Every surface undecided on the tetrahedron (also those membership does not depend on).
    pub undecided: Vec<u16>,
}

impl Local {
    /// Membership for a pattern of signs of `z` (`sign(i)` is the sign of `z[i]`, ±1).
    #[inline]
    pub(super) fn member(&self, s: &Surfaces, sign: impl Fn(usize) -> i8) -> bool {
        if !self.direct.is_empty() {
            let mut signs = self.direct.clone();
            for (i, &f) in self.z.iter().enumerate() {
                signs[f as usize] = sign(i);
            }
            return s.closed(&signs);
        }
        let mut x = 0u64;
        let mut bits = self.involved;
        while bits != 0 {
            let i = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            if sign(i) < 0 {
                x |= 1 << i;
            }
        }
        self.systems.iter().any(|rows| {
            rows.iter()
                .all(|&(m, b)| ((m & x).count_ones() % 2 == 1) == b)
        })
    }

    /// Whether membership reads the sign of `z[i]`.
    #[inline]
    pub(super) fn reads(&self, i: usize) -> bool {
        !self.direct.is_empty() || (i < 64 && self.involved >> i & 1 == 1)
    }

    /// The position of surface `s` in `z`.
    pub(super) fn index(&self, s: u16) -> Option<usize> {
        self.z.iter().position(|&x| x == s)
    }
}

/// Certifies the surfaces left undecided in `signs` (those with sign 0) on the tetrahedron `v`,
/// updating `signs`, and classifies it. `undecided` receives every surface still undecided
/// (also those membership does not depend on).
///
/// `cannot_close` has a bit per sub-robot: set, it is skipped; a sub-robot two of whose
/// certified terms disagree gets its bit set. Certified signs hold on every part of the
/// tetrahedron, so its children by bisection (which inherit its signs and these bits) skip it
/// rightly; where signs are reset (a node moved), the bits must be cleared with them.
pub(super) fn classify(
    s: &Surfaces,
    v: &[[f64; 3]; 4],
    signs: &mut [i8],
    undecided: &mut Vec<u16>,
    scratch: &mut Scratch,
    cannot_close: &mut [u64],
) -> Class {
    undecided.clear();
    let Scratch {
        bern,
        slot,
        open,
        reduced,
        pairs,
    } = scratch;
    bern.clear();
    open.clear();
    reduced.clear();
    for (i, sign) in signs.iter_mut().enumerate() {
        if *sign != 0 {
            continue;
        }
        if s.fixed[i] != 0 {
            *sign = s.fixed[i];
            continue;
        }
        let (sg, b) = certified_sign(s, i, v);
        *sign = sg;
        if sg == 0 {
            undecided.push(i as u16);
            bern.push((i as u16, b));
        }
    }
    // The sub-robots reduced by the certified signs.
    if slot.len() < signs.len() {
        slot.resize(signs.len(), u16::MAX);
    }
    let mut z: Vec<u16> = Vec::new();
    let mut closed = false;
    for (k, terms) in s.subs.iter().enumerate() {
        let bit = 1u64 << (k % 64);
        if cannot_close[k / 64] & bit != 0 {
            continue;
        }
        let mut fixed = 0i8;
        let (start, z_start) = (open.len(), z.len());
        let mut possible = true;
        for t in terms {
            let mut c = t.sign;
            let mut mask = 0u64;
            for &f in &t.factors {
                let sg = signs[f as usize];
                if sg == 0 {
                    let bit = match slot[f as usize] {
                        u16::MAX => {
                            z.push(f);
                            slot[f as usize] = (z.len() - 1) as u16;
                            z.len() - 1
                        }
                        b => b as usize,
                    };
                    mask |= 1 << bit.min(63);
                } else {
                    c *= sg;
                }
            }
            if mask == 0 {
                if fixed == 0 {
                    fixed = c;
                } else if fixed != c {
                    possible = false;
                    break;
                }
            } else {
                open.push((c, mask));
            }
        }
        if !possible {
            // Its surfaces leave `Z` again (unless an earlier sub-robot brought them).
            open.truncate(start);
            for &f in &z[z_start..] {
                slot[f as usize] = u16::MAX;
            }
            z.truncate(z_start);
            cannot_close[k / 64] |= bit;
            continue;
        }
        if open.len() == start {
            // Every term certified, all of one sign: closed throughout.
            closed = true;
            break;
        }
        reduced.push(Reduced {
            fixed,
            open: start..open.len(),
        });
    }
    for &f in &z {
        slot[f as usize] = u16::MAX;
    }
    if closed {
        return Class::Uniform(true);
    }
    if reduced.is_empty() {
        return Class::Uniform(false);
    }
    // `Z`: the undecided surfaces of the possible sub-robots, in order of first appearance.
    if z.len() > 63 {
        // Direct evaluation over every undecided surface.
        let bernstein = bern.iter().map(|(_, b)| *b).collect();
        let z: Vec<u16> = bern.iter().map(|(f, _)| *f).collect();
        return Class::Unknown(Local {
            relevant: z.clone(),
            z,
            systems: Vec::new(),
            direct: signs.to_vec(),
            involved: 0,
            bernstein,
            undecided: undecided.clone(),
        });
    }
    let n = z.len();
    // Each sub-robot closed with one sign: parity equations, reduced.
    let mut systems: Vec<Vec<(u64, bool)>> = Vec::new();
    for r in reduced.iter() {
        let targets: &[i8] = if r.fixed != 0 {
            &[r.fixed][..]
        } else {
            &[1, -1][..]
        };
        for &sigma in targets {
            if excluded_by_a_pair(s, &open[r.open.clone()], sigma, &z, bern, pairs) {
                continue;
            }
            let rows: Vec<(u64, bool)> = open[r.open.clone()]
                .iter()
                .map(|&(c, m)| (m, c != sigma))
                .collect();
            if let Some(red) = reduce(&rows) {
                if red.is_empty() {
                    // No constraint left: closed for every pattern.
                    return Class::Uniform(true);
                }
                systems.push(red);
            }
        }
    }
    if systems.is_empty() {
        return Class::Uniform(false);
    }
    // Proper subspaces can cover every pattern only if their sizes add up to it.
    let total: f64 = systems
        .iter()
        .map(|r| 2f64.powi((n - r.len()) as i32))
        .sum();
    let involved = systems
        .iter()
        .flat_map(|r| r.iter().map(|&(m, _)| m))
        .fold(0u64, |a, m| a | m);
    if total >= 2f64.powi(n as i32) {
        if n > MAX_UNDECIDED {
            return Class::Unknown(Local {
                relevant: z.clone(),
                z,
                systems,
                direct: Vec::new(),
                involved,
                bernstein: Vec::new(),
                undecided: undecided.clone(),
            });
        }
        if covers_everything(&systems, n) {
            return Class::Uniform(true);
        }
    }
    let relevant: Vec<u16> = (0..n)
        .filter(|&b| involved >> b & 1 == 1)
        .map(|b| z[b])
        .collect();
    let bernstein = z
        .iter()
        .map(|f| {
            bern.iter()
                .find(|(g, _)| g == f)
                .map(|(_, b)| *b)
                .unwrap_or([0.0; 20])
        })
        .collect();
    Class::Surface(Local {
        z,
        systems,
        direct: Vec::new(),
        involved,
        relevant,
        bernstein,
        undecided: undecided.clone(),
    })
}

/// Whether the sub-robot `r` cannot be closed with sign `sigma` anywhere in the tetrahedron
/// because two of its open terms, each one undecided surface (`z[bit]`) times a certified
/// sign, never take their needed signs together: see [`never_together_signed`]. (The sign patterns
/// treat the surfaces as independent; two surfaces a hair apart, as where cables nearly share
/// an anchor, are not, and without this their tetrahedra refine to the floor.)
fn excluded_by_a_pair(
    s: &Surfaces,
    open: &[(i8, u64)],
    sigma: i8,
    z: &[u16],
    bern: &[(u16, [f64; 20])],
    terms: &mut Vec<(usize, f64, f64)>,
) -> bool {
    // Each term as its surface's coefficients (by index in `bern`), the sign it must have
    // (c·sigma) and its rounding bound.
    terms.clear();
    for &(c, mask) in open {
        if mask.count_ones() != 1 {
            continue;
        }
        let f = z[mask.trailing_zeros() as usize];
        let Some(i) = bern.iter().position(|(g, _)| *g == f) else {
            continue;
        };
        terms.push((i, f64::from(c * sigma), s.tensors[f as usize].error()));
    }
    (0..terms.len()).any(|i| {
        (i + 1..terms.len()).any(|j| {
            let ((a, sa, ea), (b, sb, eb)) = (terms[i], terms[j]);
            never_together_signed(&bern[a].1, sa, ea, &bern[b].1, sb, eb)
        })
    })
}

/// [`never_together_signed`] of `A` and `B` themselves.
#[cfg(test)]
fn never_together(a: &[f64; 20], ea: f64, b: &[f64; 20], eb: f64) -> bool {
    never_together_signed(a, 1.0, ea, b, 1.0, eb)
}

/// Whether `sa · A` and `sb · B` (`sa`, `sb` = ±1, so the products are exact; `A`, `B` cubics
/// by their Bernstein coefficients on a tetrahedron, each within `ea`, `eb` of the exact ones)
/// are never both positive there: writing `A`, `B` for the signed ones, some `λ` in [0, 1]
/// makes every coefficient of `λA + (1 − λ)B` negative by more than twice the rounding bounds
/// (as in [`sign_of_coefficients`]) and the rounding of the sum. The Bernstein basis is
/// nonnegative and sums to one, so `λA + (1 − λ)B < 0` on the whole tetrahedron, and wherever
/// one of them is positive the other is not.
fn never_together_signed(a: &[f64; 20], sa: f64, ea: f64, b: &[f64; 20], sb: f64, eb: f64) -> bool {
    let (ea, eb) = (2.0 * ea, 2.0 * eb);
    // λ·x_c + (1 − λ)·y_c < 0 for every c, with x = a + ea, y = b + eb: an interval of λ.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for c in 0..20 {
        let (x, y) = (sa * a[c] + ea, sb * b[c] + eb);
        let d = x - y;
        if d > 0.0 {
            hi = hi.min(-y / d);
        } else if d < 0.0 {
            lo = lo.max(-y / d);
        } else if y >= 0.0 {
            return false;
        }
        if !(lo < hi) {
            return false;
        }
    }
    // The midpoint, checked directly with the rounding of the sum accounted for.
    let l = 0.5 * (lo + hi);
    (0..20).all(|c| {
        let (x, y) = (sa * a[c] + ea, sb * b[c] + eb);
        let v = l * x + (1.0 - l) * y;
        let round = 4.0 * f64::EPSILON * (l * x.abs() + (1.0 - l) * y.abs() + ea + eb);
        v + round < 0.0
    })
}

/// The rows `parity(mask & x) = rhs` reduced by Gaussian elimination over GF(2) (each pivot
/// bit in one row only); `None` when inconsistent.
fn reduce(rows: &[(u64, bool)]) -> Option<Vec<(u64, bool)>> {
    let mut piv: Vec<(u64, bool)> = Vec::with_capacity(rows.len());
    for &(mut m, mut b) in rows {
        for &(pm, pb) in &piv {
            if m >> pm.trailing_zeros() & 1 == 1 {
                m ^= pm;
                b ^= pb;
            }
        }
        if m == 0 {
            if b {
                return None;
            }
            continue;
        }
        let bit = m.trailing_zeros();
        for p in piv.iter_mut() {
            if p.0 >> bit & 1 == 1 {
                p.0 ^= m;
                p.1 ^= b;
            }
        }
        piv.push((m, b));
    }
    Some(piv)
}

/// Whether the systems' solution sets cover all `2^n` patterns: membership is evaluated 64
/// patterns at a time (the parity of a row's low six bits is a fixed word, its high bits a
/// constant per word).
fn covers_everything(systems: &[Vec<(u64, bool)>], n: usize) -> bool {
    let words = (1usize << n).div_ceil(64);
    let used = if n >= 6 {
        u64::MAX
    } else {
        (1u64 << (1 << n)) - 1
    };
    (0..words).all(|w| {
        let hi = (w as u64) << 6;
        let mut word = 0u64;
        for rows in systems {
            let mut sat = u64::MAX;
            for &(m, b) in rows {
                let low = LOW_PARITY[(m & 63) as usize];
                let flip = ((m & hi).count_ones() % 2 == 1) != b;
                // Bit j: parity(m & (hi | j)) = b.
                sat &= if flip { low } else { !low };
            }
            word |= sat;
            if word & used == used {
                break;
            }
        }
        word & used == used
    })
}

/// `LOW_PARITY[m]` has bit j set when `m & j` has odd parity (j < 64).
const LOW_PARITY: [u64; 64] = {
    let mut t = [0u64; 64];
    let mut m = 0usize;
    while m < 64 {
        let mut j = 0usize;
        while j < 64 {
            if (m & j).count_ones() % 2 == 1 {
                t[m] |= 1 << j;
            }
            j += 1;
        }
        m += 1;
    }
    t
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Frame;
    use crate::minors::{BoxPolys, MinorSet};
    use crate::robot::builtin;

    /// What a classification decides, to compare two of them.
    fn verdict(c: &Class) -> String {
        match c {
            Class::Uniform(inside) => format!("uniform {inside}"),
            Class::Unknown(l) | Class::Surface(l) => {
                let kind = if matches!(c, Class::Unknown(_)) {
                    "unknown"
                } else {
                    "surface"
                };
                format!(
                    "{kind} z {:?} relevant {:?} systems {:?} undecided {:?}",
                    l.z, l.relevant, l.systems, l.undecided
                )
            }
        }
    }

    /// A child tetrahedron that skips the sub-robots its parent found unable to close decides
    /// exactly as one that looks at them all (kntu8 at a generic orientation, random parents
    /// across the box and children by halving an edge, twice).
    #[test]
    fn children_skipping_what_cannot_close_decide_the_same() {
        let r = builtin("kntu8").unwrap();
        let frame = Frame::new(&r, [0.1, -0.05, 0.2]);
        let set = MinorSet::new(r.cable_count(), r.dof()).unwrap();
        let bp = BoxPolys::new(&frame, &set, [0.0, 0.0, 0.0], 0.5);
        let s = Surfaces::new(&bp, &set, &[[-1.0, 1.0]; 3], 0.0);
        let words = s.subs.len().div_ceil(64);
        let mut next = crate::poly::test_uniform(0x853c49e6748fea9bu64);
        let (mut scratch, mut und) = (Scratch::default(), Vec::new());
        let (mut skipped, mut compared) = (0, 0);
        for _ in 0..400 {
            let c = [0, 1, 2].map(|_| 1.6 * next() - 0.8);
            let h = 0.05 + 0.3 * next();
            let mut v: [[f64; 3]; 4] =
                std::array::from_fn(|_| [0, 1, 2].map(|k| c[k] + h * (next() - 0.5)));
            let mut signs = vec![0i8; s.len()];
            let mut flags = vec![0u64; words];
            classify(&s, &v, &mut signs, &mut und, &mut scratch, &mut flags);
            for level in 0..2 {
                // Halve edge (0, 1 + level): the child keeps vertex 0's side.
                let e = 1 + level;
                v[e] = [0, 1, 2].map(|k| 0.5 * (v[0][k] + v[e][k]));
                let (mut a, mut fa) = (signs.clone(), flags.clone());
                let (mut b, mut fb) = (signs.clone(), vec![0u64; words]);
                let ca = classify(&s, &v, &mut a, &mut und, &mut scratch, &mut fa);
                let cb = classify(&s, &v, &mut b, &mut und, &mut scratch, &mut fb);
                assert_eq!(verdict(&ca), verdict(&cb));
                assert_eq!(a, b);
                skipped += flags.iter().map(|w| w.count_ones()).sum::<u32>();
                compared += 1;
                (signs, flags) = (a, fa);
            }
        }
        assert!(
            compared == 800 && skipped > 800,
            "{skipped} sub-robots skipped"
        );
    }

    fn solves(rows: &[(u64, bool)], x: u64) -> bool {
        rows.iter()
            .all(|&(m, b)| ((m & x).count_ones() % 2 == 1) == b)
    }

    /// Degree-3 Bernstein coefficients of a linear function on the unit tetrahedron: its values
    /// at the 20 domain points (i, j, k)/3 (any order: `never_together` reads them one by one).
    fn linear_net(f: impl Fn([f64; 3]) -> f64) -> [f64; 20] {
        let mut out = [0.0; 20];
        let mut n = 0;
        for i in 0..=3 {
            for j in 0..=3 - i {
                for k in 0..=3 - i - j {
                    out[n] = f([i as f64 / 3.0, j as f64 / 3.0, k as f64 / 3.0]);
                    n += 1;
                }
            }
        }
        out
    }

    #[test]
    fn never_together_proves_disjoint_half_spaces_only() {
        // x > 0.6 and x < 0.39 never meet; x > 0.3 and x < 0.5 do.
        let a = linear_net(|p| p[0] - 0.6);
        let b = linear_net(|p| 0.39 - p[0]);
        assert!(never_together(&a, 1e-15, &b, 1e-15));
        let a = linear_net(|p| p[0] - 0.3);
        let b = linear_net(|p| 0.5 - p[0]);
        assert!(!never_together(&a, 1e-15, &b, 1e-15));
        // Touching (x > 0.5 and x < 0.5) is not proved: the combination is zero, not negative.
        let a = linear_net(|p| p[0] - 0.5);
        let b = linear_net(|p| 0.5 - p[0]);
        assert!(!never_together(&a, 0.0, &b, 0.0));
        // Random planes: whenever a pair is proved, no point of the tetrahedron has both
        // positive (checked on a fine lattice), and the rounding bound is respected.
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut proved = 0;
        for _ in 0..2000 {
            let (ca, cb) = (
                [next(), next(), next(), next()],
                [next(), next(), next(), next()],
            );
            let fa = |p: [f64; 3]| ca[0] * p[0] + ca[1] * p[1] + ca[2] * p[2] + ca[3];
            let fb = |p: [f64; 3]| cb[0] * p[0] + cb[1] * p[1] + cb[2] * p[2] + cb[3];
            if !never_together(&linear_net(fa), 1e-12, &linear_net(fb), 1e-12) {
                continue;
            }
            proved += 1;
            let n = 24;
            for i in 0..=n {
                for j in 0..=n - i {
                    for k in 0..=n - i - j {
                        let p = [i, j, k].map(|x| x as f64 / n as f64);
                        assert!(fa(p) <= 0.0 || fb(p) <= 0.0, "{ca:?} {cb:?} at {p:?}");
                    }
                }
            }
        }
        assert!(proved > 100, "{proved}");
    }

    #[test]
    fn reduction_keeps_the_solutions_and_covering_is_exact() {
        let mut seed = 99u64;
        for _ in 0..300 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let n = 2 + (seed >> 60) as usize % 9;
            let k = (seed >> 40) as usize % 3 + 1;
            let mut systems = Vec::new();
            for s in 0..k {
                let rows: Vec<(u64, bool)> = (0..1 + (seed >> (20 + s)) as usize % 3)
                    .map(|i| {
                        let r = seed.rotate_left(7 * (i + 3 * s) as u32 + 3);
                        (r & ((1 << n) - 1), r >> 63 == 1)
                    })
                    .collect();
                let red = reduce(&rows);
                for x in 0..1u64 << n {
                    assert_eq!(red.as_ref().is_some_and(|r| solves(r, x)), solves(&rows, x));
                }
                if let Some(r) = red {
                    systems.push(r);
                }
            }
            if systems.is_empty() {
                continue;
            }
            let want = (0..1u64 << n).all(|x| systems.iter().any(|r| solves(r, x)));
            assert_eq!(covers_everything(&systems, n), want, "{systems:?} n {n}");
        }
    }
}
