//! A spatial index of axis-aligned boxes that stays fast where the mesh is crowded.
//!
//! The mesh is graded: cells at the floor along a singular curve are a million times smaller
//! than those on a smooth patch, so a uniform grid sized to the average triangle puts
//! thousands of triangles in one bucket exactly where the sliver removal and the crossing
//! check look (kntu8: about 6 000 candidates a query, 2.5 M for 400 collapses). Here the boxes
//! are the leaves of a bounding-volume hierarchy (split at the median of the widest axis of
//! their centres, [`LEAF`] boxes a leaf), which adapts to any grading.
//!
//! **Guaranteed**: a query returns, sorted and without repeats, every stored box whose closed
//! box meets the query's closed box, and no other (each candidate is tested exactly against
//! the query, and every node's box contains the current boxes below it). A box changed in
//! place is stored again with [`BoxIndex::insert`]: its node and their ancestors grow to hold
//! it. **Not guaranteed**: the cost of a query once many boxes have grown far (the hierarchy is
//! not rebuilt; the sliver removal moves vertices by less than a hair).

/// A closed axis-aligned box: `[lo, hi]` on each axis.
pub(super) type Aabb = [[f64; 2]; 3];

/// Boxes a leaf of the hierarchy holds at most.
const LEAF: usize = 4;

/// The closed box of a triangle.
pub(super) fn triangle_box(p: [[f64; 3]; 3]) -> Aabb {
    [0, 1, 2].map(|k| {
        [
            p[0][k].min(p[1][k]).min(p[2][k]),
            p[0][k].max(p[1][k]).max(p[2][k]),
        ]
    })
}

/// Whether two closed boxes meet.
#[inline]
pub(super) fn boxes_meet(a: &Aabb, b: &Aabb) -> bool {
    (0..3).all(|k| a[k][0] <= b[k][1] && b[k][0] <= a[k][1])
}

/// A node of the hierarchy: its box (holding every box below it), its boxes
/// (`order[start..end]`) and its children.
struct Node {
    bounds: Aabb,
    start: u32,
    end: u32,
    children: Option<(u32, u32)>,
    parent: u32,
}

/// Boxes by id in a bounding-volume hierarchy (see the module docs).
pub(super) struct BoxIndex {
    boxes: Vec<Aabb>,
    order: Vec<u32>,
    nodes: Vec<Node>,
    /// The leaf holding each id of the first build.
    leaf: Vec<u32>,
    /// Ids stored after the build (tested one by one).
    extra: Vec<u32>,
}

/// The smallest box holding both.
fn union(a: &Aabb, b: &Aabb) -> Aabb {
    [0, 1, 2].map(|k| [a[k][0].min(b[k][0]), a[k][1].max(b[k][1])])
}

const EMPTY: Aabb = [[f64::INFINITY, f64::NEG_INFINITY]; 3];

impl BoxIndex {
    /// An index over `boxes` (id = position).
    pub(super) fn new(boxes: Vec<Aabb>) -> BoxIndex {
        let n = boxes.len();
        let mut index = BoxIndex {
            order: (0..n as u32).collect(),
            boxes,
            nodes: Vec::new(),
            leaf: vec![u32::MAX; n],
            extra: Vec::new(),
        };
        if n > 0 {
            index.build(0, n, u32::MAX);
        }
        index
    }

    fn build(&mut self, start: usize, end: usize, parent: u32) -> u32 {
        let mut bounds = EMPTY;
        for &i in &self.order[start..end] {
            bounds = union(&bounds, &self.boxes[i as usize]);
        }
        let id = self.nodes.len() as u32;
        self.nodes.push(Node {
            bounds,
            start: start as u32,
            end: end as u32,
            children: None,
            parent,
        });
        if end - start <= LEAF {
            for &i in &self.order[start..end] {
                self.leaf[i as usize] = id;
            }
            return id;
        }
        let centre = |b: &Aabb, k: usize| b[k][0] * 0.5 + b[k][1] * 0.5;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &i in &self.order[start..end] {
            for k in 0..3 {
                let c = centre(&self.boxes[i as usize], k);
                lo[k] = lo[k].min(c);
                hi[k] = hi[k].max(c);
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .unwrap_or(0);
        let mid = (start + end) / 2;
        let boxes = &self.boxes;
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            centre(&boxes[a as usize], axis)
                .total_cmp(&centre(&boxes[b as usize], axis))
                .then(a.cmp(&b))
        });
        let a = self.build(start, mid, id);
        let b = self.build(mid, end, id);
        self.nodes[id as usize].children = Some((a, b));
        id
    }

    /// Stores box `b` under `id` (again, if `id` was stored before: its box is now `b`).
    pub(super) fn insert(&mut self, id: u32, b: Aabb) {
        let i = id as usize;
        if i >= self.boxes.len() {
            self.boxes.resize(i + 1, EMPTY);
            self.leaf.resize(i + 1, u32::MAX);
        }
        self.boxes[i] = b;
        let mut n = self.leaf[i];
        if n == u32::MAX {
            if !self.extra.contains(&id) {
                self.extra.push(id);
            }
            return;
        }
        while n != u32::MAX {
            let node = &mut self.nodes[n as usize];
            let grown = union(&node.bounds, &b);
            if grown == node.bounds {
                break;
            }
            node.bounds = grown;
            n = node.parent;
        }
    }

    /// The box stored under `id`.
    pub(super) fn bounds(&self, id: u32) -> Aabb {
        self.boxes[id as usize]
    }

    /// Appends to `out` (cleared first) the ids whose boxes meet `q`, sorted, without
    /// repeats.
    pub(super) fn query(&self, q: &Aabb, out: &mut Vec<u32>) {
        out.clear();
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        if !self.nodes.is_empty() {
            stack.push(0);
        }
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            if !boxes_meet(&node.bounds, q) {
                continue;
            }
            match node.children {
                Some((a, b)) => {
                    stack.push(b);
                    stack.push(a);
                }
                None => out.extend(
                    self.order[node.start as usize..node.end as usize]
                        .iter()
                        .filter(|&&i| boxes_meet(&self.boxes[i as usize], q)),
                ),
            }
        }
        out.extend(
            self.extra
                .iter()
                .filter(|&&i| boxes_meet(&self.boxes[i as usize], q)),
        );
        out.sort_unstable();
        out.dedup();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (no RNG dependency in unit tests).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Boxes of sizes over twelve orders of magnitude, crowded in one corner.
    fn graded_boxes(n: usize, seed: u64) -> Vec<Aabb> {
        let mut s = seed;
        (0..n)
            .map(|i| {
                let size = 10f64.powf(-12.0 * lcg(&mut s));
                let crowd = if i % 2 == 0 { 1e-6 } else { 1.0 };
                [0, 1, 2].map(|_| {
                    let lo = crowd * lcg(&mut s);
                    [lo, lo + size * lcg(&mut s)]
                })
            })
            .collect()
    }

    /// Every query (and every stored box as a query) against all of `boxes`, one by one.
    fn assert_queries_are_exact(index: &BoxIndex, boxes: &[Aabb], queries: &[Aabb]) {
        let mut out = Vec::new();
        for q in queries.iter().chain(boxes) {
            index.query(q, &mut out);
            let brute: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&i| boxes_meet(&boxes[i as usize], q))
                .collect();
            assert_eq!(out, brute);
        }
    }

    #[test]
    fn a_query_returns_exactly_the_boxes_that_meet_it() {
        let boxes = graded_boxes(600, 7);
        let index = BoxIndex::new(boxes.clone());
        assert_queries_are_exact(&index, &boxes, &graded_boxes(300, 11));
    }

    #[test]
    fn a_box_inserted_again_is_found_where_it_is_now() {
        let mut boxes = graded_boxes(200, 3);
        let mut index = BoxIndex::new(boxes.clone());
        let moved = [[5.0, 5.5], [5.0, 5.0], [-1.0, -0.5]];
        index.insert(17, moved);
        boxes[17] = moved;
        // A box larger than the coarsest cell, stored later.
        let large = [[-3.0, 9.0], [-3.0, 9.0], [-3.0, 9.0]];
        index.insert(200, large);
        boxes.push(large);
        assert_queries_are_exact(&index, &boxes, &graded_boxes(100, 5));
    }

    #[test]
    fn touching_boxes_meet() {
        let a = [[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]];
        let b = [[1.0, 2.0], [1.0, 1.0], [-1.0, 0.0]];
        let index = BoxIndex::new(vec![a]);
        let mut out = Vec::new();
        index.query(&b, &mut out);
        assert_eq!(out, vec![0]);
    }
}
