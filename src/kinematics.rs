//! Poses and the structure matrix A (n×m).
//!
//! Column i of A is the wrench cable i applies per unit tension: spatial `[u_i; (R b_i) × u_i]`,
//! planar `[u_i; ((R b_i) × u_i)_z]`, point kinds `u_i`, with `u_i` the unit vector from the
//! platform attachment to the frame anchor and moments about the platform frame origin. The
//! paper's Jacobian is `J = -Aᵀ`.
//!
//! The *scaled* structure matrix uses the unnormalized `d_i = anchor - attachment` instead of
//! `u_i`; it has the same minors' signs, and at fixed orientation its minors are polynomials in
//! the position (see [`crate::minors`]).

use crate::error::ErrorClass;
use crate::robot::{Robot, RobotKind};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Errors raised when evaluating kinematics at a pose.
#[derive(Debug, thiserror::Error)]
pub enum KinematicsError {
    /// A cable has zero length at the pose (attachment on its anchor): its direction is undefined.
    #[error("cable {cable} has zero length at this pose: its direction is undefined")]
    ZeroLength {
        /// 1-based cable number.
        cable: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("pose {field} = {value} is not a finite number")]
    NotFinite {
        /// `position` or `orientation`.
        field: &'static str,
        /// The value.
        value: f64,
    },
}

impl KinematicsError {
    /// What kind of failure this is (always bad input).
    pub fn class(&self) -> ErrorClass {
        ErrorClass::BadInput
    }
}

/// A platform pose: position of the platform frame origin and orientation.
///
/// Spatial: `R = Rz(g)·Ry(b)·Rx(a)` with `orientation_deg = [a, b, g]`. Planar: `R = Rz(phi)` with
/// `orientation_deg = [0, 0, phi]`. Point kinds ignore the orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position, metres (z = 0 for planar kinds).
    pub position: [f64; 3],
    /// Angles in degrees, `[a, b, g]` (planar: only g = phi is used).
    pub orientation_deg: [f64; 3],
}

impl Pose {
    /// A pose at `position` with zero rotation.
    pub fn at(position: [f64; 3]) -> Pose {
        Pose {
            position,
            orientation_deg: [0.0; 3],
        }
    }

    /// The rotation matrix `Rz(g)·Ry(b)·Rx(a)`.
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation_matrix(self.orientation_deg)
    }
}

/// `Rz(g)·Ry(b)·Rx(a)` for angles `[a, b, g]` in degrees.
pub fn rotation_matrix(deg: [f64; 3]) -> Matrix3<f64> {
    let [a, b, g] = deg.map(f64::to_radians);
    let (sa, ca) = a.sin_cos();
    let (sb, cb) = b.sin_cos();
    let (sg, cg) = g.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
    let ry = Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb);
    let rz = Matrix3::new(cg, -sg, 0.0, sg, cg, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

/// This tool's angles `[a, b, g]` (degrees, `R = Rz(g)·Ry(b)·Rx(a)`) of the orientation that
/// CASPR's `SPATIAL_EULER_XYZ` joint gives for its coordinates `[α, β, γ]` (radians,
/// `R = Rx(α)·Ry(β)·Rz(γ)`). Both describe the same rotation matrix; at `b = ±90°` (gimbal lock)
/// `a` is taken as 0.
pub fn orientation_from_caspr_xyz(q_rad: [f64; 3]) -> [f64; 3] {
    let [al, be, ga] = q_rad;
    let r = rotation_matrix([0.0, 0.0, ga.to_degrees()]); // Rz(γ)
    let r = rotation_matrix([0.0, be.to_degrees(), 0.0]) * r; // Ry(β)·Rz(γ)
    let r = rotation_matrix([al.to_degrees(), 0.0, 0.0]) * r; // Rx(α)·Ry(β)·Rz(γ)
                                                              // R = Rz(g)·Ry(b)·Rx(a): R[2][0] = -sin b, R[2][1] = cos b sin a, R[2][2] = cos b cos a,
                                                              // R[1][0] = sin g cos b, R[0][0] = cos g cos b.
    let sb = (-r[(2, 0)]).clamp(-1.0, 1.0);
    let b = sb.asin();
    let (a, g) = if b.cos() > GIMBAL_LOCK_COS {
        (r[(2, 1)].atan2(r[(2, 2)]), r[(1, 0)].atan2(r[(0, 0)]))
    } else {
        // cos b = 0: only g ∓ a is defined; take a = 0, and g from the first two columns.
        (0.0, (-r[(0, 1)]).atan2(r[(1, 1)]))
    };
    // `+ 0.0` turns a negative zero into zero.
    [a, b, g].map(|x| x.to_degrees() + 0.0)
}

/// Below this cosine of b the angles a and g of `Rz(g)·Ry(b)·Rx(a)` are not separable (gimbal
/// lock); the conversion from CASPR angles then sets a = 0.
const GIMBAL_LOCK_COS: f64 = 1e-12;

/// The orientation actually used by a kind: planar kinds keep only phi, point kinds none.
pub fn effective_orientation(kind: RobotKind, deg: [f64; 3]) -> [f64; 3] {
    match kind {
        RobotKind::Spatial => deg,
        RobotKind::Planar => [0.0, 0.0, deg[2]],
        RobotKind::PointSpatial | RobotKind::PointPlanar => [0.0; 3],
    }
}

/// The point about which the moments of a minor's columns are taken. Any fixed point gives
/// the same minors (moving it adds multiples of the force rows to the moment rows); a point
/// that several of the minor's cables pass through makes their moments exact zeros.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MomentPoint {
    /// The platform frame origin (the structure matrix's own convention).
    Platform,
    /// Cable k's frame anchor.
    Anchor(usize),
    /// Cable k's platform attachment point.
    Attachment(usize),
}

/// Per-cable data at a fixed orientation: the rotated attachment `R b_i` and the anchor `a_i`.
///
/// Precomputing this makes repeated evaluation at many positions (slices) cheap.
#[derive(Debug, Clone)]
pub struct Frame {
    kind: RobotKind,
    anchors: Vec<Vector3<f64>>,
    attach: Vec<Vector3<f64>>,
}

impl Frame {
    /// The same frame in the coordinates `(p − center)/scale`, every coordinate rounded by
    /// `round` (the mesher's unit-free problem: the same robot in other units, or shifted,
    /// gives the same rounded frame).
    pub fn normalized(&self, center: [f64; 3], scale: f64, round: impl Fn(f64) -> f64) -> Frame {
        let c = Vector3::from(center);
        Frame {
            kind: self.kind,
            anchors: self
                .anchors
                .iter()
                .map(|a| ((a - c) / scale).map(&round))
                .collect(),
            attach: self
                .attach
                .iter()
                .map(|b| (b / scale).map(&round))
                .collect(),
        }
    }

    /// Rotates the attachments of `robot` by the orientation `deg` (see [`Pose`]).
    pub fn new(robot: &Robot, deg: [f64; 3]) -> Frame {
        let r = rotation_matrix(effective_orientation(robot.kind, deg));
        Frame {
            kind: robot.kind,
            anchors: robot.cables.iter().map(|c| Vector3::from(c.base)).collect(),
            attach: robot
                .cables
                .iter()
                .map(|c| r * Vector3::from(c.platform))
                .collect(),
        }
    }

    /// The effective anchors `a_i - R b_i`: the platform origin's position at which cable i has
    /// zero length. Every wrench-closed position lies in the open convex hull of these points
    /// (force balance `Σ f_i/L_i (a_i - R b_i - p) = 0` with all weights positive).
    pub fn effective_anchors(&self) -> Vec<[f64; 3]> {
        self.anchors
            .iter()
            .zip(&self.attach)
            .map(|(a, rb)| [a.x - rb.x, a.y - rb.y, a.z - rb.z])
            .collect()
    }

    /// The largest attachment distance `|R b_i|` from the platform origin (zero for point
    /// masses): the length that turns a moment row into a force row's units.
    pub fn attachment_radius(&self) -> f64 {
        match self.kind {
            RobotKind::Spatial => self.attach.iter().map(|b| b.norm()).fold(0.0, f64::max),
            RobotKind::Planar => self
                .attach
                .iter()
                .map(|b| (b.x * b.x + b.y * b.y).sqrt())
                .fold(0.0, f64::max),
            _ => 0.0,
        }
    }

    /// The kind of robot.
    pub fn kind(&self) -> RobotKind {
        self.kind
    }

    /// Number of rows n.
    pub fn dof(&self) -> usize {
        self.kind.dof()
    }

    /// Number of cables m.
    pub fn cables(&self) -> usize {
        self.anchors.len()
    }

    /// Writes column i of the scaled structure matrix at `p` into `col` (length n):
    /// `d = a_i - p - R b_i` and its moment `(R b_i) × d`. Returns `|d|`.
    #[inline]
    pub fn scaled_column(&self, i: usize, p: &[f64; 3], col: &mut [f64]) -> f64 {
        let d = self.cable_vector(i, p);
        self.write(d, self.attach[i].cross(&d), col);
        match self.kind {
            RobotKind::Planar | RobotKind::PointPlanar => (d.x * d.x + d.y * d.y).sqrt(),
            _ => d.norm(),
        }
    }

    /// Cable i's scaled vector at `p`: from the attachment to the anchor, `a_i - p - R b_i`.
    #[inline]
    fn cable_vector(&self, i: usize, p: &[f64; 3]) -> Vector3<f64> {
        let (a, rb) = (self.anchors[i], self.attach[i]);
        Vector3::new(a.x - p[0] - rb.x, a.y - p[1] - rb.y, a.z - p[2] - rb.z)
    }

    /// The lever `e_i` of cable i's moment about the point `r`: the moment is `e_i × d_i`
    /// (`d_i` the scaled cable vector), `e_i` a point of the cable's line relative to `r`,
    /// computed from the cables' data so that it is exact for shared points.
    #[inline]
    pub fn lever(&self, i: usize, r: MomentPoint) -> Vector3<f64> {
        match r {
            MomentPoint::Platform => self.attach[i],
            MomentPoint::Anchor(k) => self.anchors[i] - self.anchors[k],
            MomentPoint::Attachment(k) => self.attach[i] - self.attach[k],
        }
    }

    /// Column i of the scaled structure matrix at `p` with moments about `r` (a row operation
    /// away from [`Frame::scaled_column`], the same for every column of a minor, so every minor
    /// keeps its value).
    #[inline]
    pub fn column_about(&self, i: usize, p: &[f64; 3], r: MomentPoint, col: &mut [f64]) {
        let d = self.cable_vector(i, p);
        self.write(d, self.lever(i, r).cross(&d), col);
    }

    /// `column j − column i` at `p` with moments about `r`, computed from the differences of
    /// the two cables' anchors and attachments rather than of the two columns: two nearly
    /// coincident cables then give a small difference to full relative precision instead of the
    /// rounding of two large columns.
    #[inline]
    pub fn difference_about(
        &self,
        i: usize,
        j: usize,
        p: &[f64; 3],
        r: MomentPoint,
        col: &mut [f64],
    ) {
        let (bi, bj) = (self.attach[i], self.attach[j]);
        let dd = (self.anchors[j] - self.anchors[i]) - (bj - bi);
        let dj = self.cable_vector(j, p);
        let de = match r {
            MomentPoint::Anchor(_) => self.anchors[j] - self.anchors[i],
            _ => bj - bi,
        };
        let mo = de.cross(&dj) + self.lever(i, r).cross(&dd);
        self.write(dd, mo, col);
    }

    /// Writes a force and a moment as a column of this kind.
    #[inline]
    fn write(&self, f: Vector3<f64>, mo: Vector3<f64>, col: &mut [f64]) {
        match self.kind {
            RobotKind::Spatial => col[..6].copy_from_slice(&[f.x, f.y, f.z, mo.x, mo.y, mo.z]),
            RobotKind::Planar => {
                col[0] = f.x;
                col[1] = f.y;
                col[2] = mo.z;
            }
            RobotKind::PointSpatial => col[..3].copy_from_slice(&[f.x, f.y, f.z]),
            RobotKind::PointPlanar => {
                col[0] = f.x;
                col[1] = f.y;
            }
        }
    }

    /// The distance between two cables' anchors.
    pub fn anchor_distance(&self, i: usize, j: usize) -> f64 {
        (self.anchors[j] - self.anchors[i]).norm()
    }

    /// The distance between two cables' (rotated) attachments.
    pub fn attachment_distance(&self, i: usize, j: usize) -> f64 {
        (self.attach[j] - self.attach[i]).norm()
    }

    /// A distance between two cables' geometry (anchors and attachments): small for nearly
    /// coincident cables, whose columns are nearly equal everywhere.
    pub fn cable_distance(&self, i: usize, j: usize) -> f64 {
        self.anchor_distance(i, j) + self.attachment_distance(i, j)
    }

    /// The scaled structure matrix (columns not normalized) at position `p`, column-major n×m
    /// into `out` (length n·m); returns the column lengths' minimum.
    pub fn scaled_matrix_into(&self, p: &[f64; 3], out: &mut [f64]) -> f64 {
        let n = self.dof();
        let mut min_len = f64::INFINITY;
        for i in 0..self.cables() {
            let l = self.scaled_column(i, p, &mut out[i * n..(i + 1) * n]);
            min_len = min_len.min(l);
        }
        min_len
    }

    /// The structure matrix (unit cable directions) at position `p`.
    pub fn structure_matrix(&self, p: &[f64; 3]) -> Result<DMatrix<f64>, KinematicsError> {
        let n = self.dof();
        let m = self.cables();
        let mut a = DMatrix::zeros(n, m);
        let mut col = [0.0; 6];
        for i in 0..m {
            let l = self.scaled_column(i, p, &mut col);
            if !(l > 0.0) {
                return Err(KinematicsError::ZeroLength { cable: i + 1 });
            }
            for r in 0..n {
                a[(r, i)] = col[r] / l;
            }
        }
        Ok(a)
    }
}

/// The structure matrix A (n×m) of `robot` at `pose`.
pub fn structure_matrix(robot: &Robot, pose: &Pose) -> Result<DMatrix<f64>, KinematicsError> {
    check_pose(pose)?;
    Frame::new(robot, pose.orientation_deg).structure_matrix(&planar_position(robot.kind, pose))
}

/// Refuses NaN or infinite coordinates.
pub fn check_pose(pose: &Pose) -> Result<(), KinematicsError> {
    for &v in &pose.position {
        if !v.is_finite() {
            return Err(KinematicsError::NotFinite {
                field: "position",
                value: v,
            });
        }
    }
    for &v in &pose.orientation_deg {
        if !v.is_finite() {
            return Err(KinematicsError::NotFinite {
                field: "orientation",
                value: v,
            });
        }
    }
    Ok(())
}

fn planar_position(kind: RobotKind, pose: &Pose) -> [f64; 3] {
    let mut p = pose.position;
    if kind.dim() == 2 {
        p[2] = 0.0;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::builtin;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn point_planar_columns_are_unit_directions() {
        let r = builtin("point-triangle").unwrap();
        let a = structure_matrix(&r, &Pose::at([0.25, 0.25, 0.0])).unwrap();
        // anchor (0,0): direction (-1,-1)/sqrt2; (1,0): (0.75,-0.25)/|.|; (0,1): (-0.25,0.75)/|.|
        let s = 0.5f64.sqrt();
        assert!(close(a[(0, 0)], -s) && close(a[(1, 0)], -s));
        let l = (0.75f64 * 0.75 + 0.25 * 0.25).sqrt();
        assert!(close(a[(0, 1)], 0.75 / l) && close(a[(1, 1)], -0.25 / l));
        assert!(close(a[(0, 2)], -0.25 / l) && close(a[(1, 2)], 0.75 / l));
    }

    #[test]
    fn point_spatial_columns_are_unit_directions() {
        let r = builtin("point-tetra").unwrap();
        let a = structure_matrix(&r, &Pose::at([0.1, 0.2, 0.3])).unwrap();
        // anchor (0,0,1): d = (-0.1, -0.2, 0.7)
        let d = Vector3::new(-0.1f64, -0.2, 0.7);
        let u = d / d.norm();
        assert_eq!(a.nrows(), 3);
        for k in 0..3 {
            assert!(close(a[(k, 3)], u[k]));
        }
        // anchor (0,0,0): d = (-0.1, -0.2, -0.3)
        let d = Vector3::new(-0.1f64, -0.2, -0.3);
        let u = d / d.norm();
        for k in 0..3 {
            assert!(close(a[(k, 0)], u[k]));
        }
    }

    #[test]
    fn planar_moment_is_cross_product_z() {
        let r = builtin("kntu-planar").unwrap();
        // At the origin, phi = 90 deg: R b_1 = Rz(90)(-0.15, 0) = (0, -0.15).
        let pose = Pose {
            position: [0.0, 0.0, 0.0],
            orientation_deg: [0.0, 0.0, 90.0],
        };
        let a = structure_matrix(&r, &pose).unwrap();
        // cable 1: anchor (-1.12, -1.05), attachment (0, -0.15): d = (-1.12, -0.9)
        let d = (-1.12f64, -0.9f64);
        let l = (d.0 * d.0 + d.1 * d.1).sqrt();
        assert!(close(a[(0, 0)], d.0 / l) && close(a[(1, 0)], d.1 / l));
        let mz = (0.0 * d.1 - (-0.15) * d.0) / l;
        assert!(close(a[(2, 0)], mz), "{} vs {mz}", a[(2, 0)]);
    }

    #[test]
    fn spatial_columns_hand_computed() {
        let r = builtin("kntu8").unwrap();
        let a = structure_matrix(&r, &Pose::at([0.0, 0.0, -0.05])).unwrap();
        // cable 1: anchor (0.5,0.5,0.5), b = (0.1,-0.1,0.05): d = (0.4, 0.6, 0.5)
        let d = Vector3::new(0.4, 0.6, 0.5);
        let u = d / d.norm();
        let mo = Vector3::new(0.1, -0.1, 0.05).cross(&u);
        for k in 0..3 {
            assert!(close(a[(k, 0)], u[k]));
            assert!(close(a[(k + 3, 0)], mo[k]));
        }
    }

    #[test]
    fn caspr_euler_xyz_angles_convert_to_the_same_rotation() {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut cases = vec![[0.3, -1.2, 2.5], [0.0, std::f64::consts::FRAC_PI_2, 0.4]];
        for _ in 0..50 {
            cases.push([0, 1, 2].map(|_| (next() - 0.5) * 2.0 * std::f64::consts::PI));
        }
        for q in cases {
            let (sa, ca) = q[0].sin_cos();
            let (sb, cb) = q[1].sin_cos();
            let (sg, cg) = q[2].sin_cos();
            let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
            let ry = Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb);
            let rz = Matrix3::new(cg, -sg, 0.0, sg, cg, 0.0, 0.0, 0.0, 1.0);
            let caspr = rx * ry * rz;
            let ours = rotation_matrix(orientation_from_caspr_xyz(q));
            assert!(
                (caspr - ours).abs().max() < 1e-12,
                "{q:?}: {caspr} vs {ours}"
            );
        }
    }

    #[test]
    fn rotation_convention_is_zyx() {
        let r = rotation_matrix([90.0, 0.0, 0.0]);
        // Rx(90) maps y to z.
        let v = r * Vector3::new(0.0, 1.0, 0.0);
        assert!(close(v.z, 1.0));
        let r = rotation_matrix([90.0, 0.0, 90.0]);
        // Rz(90)·Rx(90): y -> z -> z; x -> x -> y
        let v = r * Vector3::new(1.0, 0.0, 0.0);
        assert!(close(v.y, 1.0));
    }

    #[test]
    fn zero_length_is_an_error() {
        let r = builtin("point-triangle").unwrap();
        let e = structure_matrix(&r, &Pose::at([1.0, 0.0, 0.0])).unwrap_err();
        assert!(matches!(e, KinematicsError::ZeroLength { cable: 2 }));
    }
}
