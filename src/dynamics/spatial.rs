//! A small 3-D algebra generic over [`Scalar`]: vectors, 3×3 matrices (row-major), and the few
//! mixed products (jet × constant) the algorithms need. Model constants are `f64`; the moving
//! quantities are `S` (f64 or a jet).

use std::ops::{Add, AddAssign, Neg, Sub, SubAssign};

use super::jet::Scalar;

/// A 3-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3<S> {
    pub x: S,
    pub y: S,
    pub z: S,
}

impl<S: Scalar> Vec3<S> {
    #[inline(always)]
    pub fn new(x: S, y: S, z: S) -> Self {
        Self { x, y, z }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Self::new(S::zero(), S::zero(), S::zero())
    }
    /// A constant vector.
    #[inline(always)]
    pub fn from_const(v: &Vec3<f64>) -> Self {
        Self::new(S::constant(v.x), S::constant(v.y), S::constant(v.z))
    }
    #[inline(always)]
    pub fn cross(&self, o: &Self) -> Self {
        Self::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    /// `self × c` for a constant `c`.
    #[inline(always)]
    pub fn cross_const(&self, c: &Vec3<f64>) -> Self {
        Self::new(
            self.y * c.z - self.z * c.y,
            self.z * c.x - self.x * c.z,
            self.x * c.y - self.y * c.x,
        )
    }
    /// `c × self` for a constant `c`.
    #[inline(always)]
    pub fn const_cross(c: &Vec3<f64>, v: &Self) -> Self {
        Self::new(
            v.z * c.y - v.y * c.z,
            v.x * c.z - v.z * c.x,
            v.y * c.x - v.x * c.y,
        )
    }
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> S {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub fn dot_const(&self, c: &Vec3<f64>) -> S {
        self.x * c.x + self.y * c.y + self.z * c.z
    }
    #[inline(always)]
    pub fn scale(&self, s: S) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
    #[inline(always)]
    pub fn scale_const(&self, s: f64) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }
    /// Rotation by `Rz(θ)ᵀ` given `(cos θ, sin θ)`: coordinates in a frame turned by θ about z.
    #[inline(always)]
    pub fn rotate_z_inverse(&self, c: S, s: S) -> Self {
        Self::new(c * self.x + s * self.y, c * self.y - s * self.x, self.z)
    }
    /// Rotation by `Rz(θ)` given `(cos θ, sin θ)`.
    #[inline(always)]
    pub fn rotate_z(&self, c: S, s: S) -> Self {
        Self::new(c * self.x - s * self.y, s * self.x + c * self.y, self.z)
    }
}

impl Vec3<f64> {
    pub const fn c(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }
    pub fn from_array(a: [f64; 3]) -> Self {
        Self::c(a[0], a[1], a[2])
    }
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
    pub fn norm(&self) -> f64 {
        self.dot(self).sqrt()
    }
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

impl<S: Scalar> Add for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl<S: Scalar> Sub for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl<S: Scalar> Neg for Vec3<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }
}
impl<S: Scalar> AddAssign for Vec3<S> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        self.x += o.x;
        self.y += o.y;
        self.z += o.z;
    }
}
impl<S: Scalar> SubAssign for Vec3<S> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        self.x -= o.x;
        self.y -= o.y;
        self.z -= o.z;
    }
}

/// A 3×3 matrix, row-major: `m[row][col]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3<S> {
    pub m: [[S; 3]; 3],
}

impl<S: Scalar> Mat3<S> {
    #[inline(always)]
    pub fn identity() -> Self {
        let (o, z) = (S::constant(1.0), S::zero());
        Self {
            m: [[o, z, z], [z, o, z], [z, z, o]],
        }
    }
    /// A constant matrix.
    #[inline(always)]
    pub fn from_const(c: &Mat3<f64>) -> Self {
        let mut m = [[S::zero(); 3]; 3];
        for (row, crow) in m.iter_mut().zip(&c.m) {
            for (e, ce) in row.iter_mut().zip(crow) {
                *e = S::constant(*ce);
            }
        }
        Self { m }
    }
    /// Column `j`.
    #[inline(always)]
    pub fn column(&self, j: usize) -> Vec3<S> {
        Vec3::new(self.m[0][j], self.m[1][j], self.m[2][j])
    }
    /// `self · c` for a constant matrix `c`.
    #[inline(always)]
    pub fn mul_const(&self, c: &Mat3<f64>) -> Self {
        let mut m = [[S::zero(); 3]; 3];
        for (row, srow) in m.iter_mut().zip(&self.m) {
            for (j, e) in row.iter_mut().enumerate() {
                *e = srow[0] * c.m[0][j] + srow[1] * c.m[1][j] + srow[2] * c.m[2][j];
            }
        }
        Self { m }
    }
    /// `self · Rz(θ)` given `(cos θ, sin θ)`: column 0 → c·col0 + s·col1, column 1 → −s·col0 + c·col1.
    #[inline(always)]
    pub fn mul_rz(&self, c: S, s: S) -> Self {
        let mut m = self.m;
        for row in &mut m {
            let (a, b) = (row[0], row[1]);
            row[0] = a * c + b * s;
            row[1] = b * c - a * s;
        }
        Self { m }
    }
    /// `self · v`.
    #[inline(always)]
    pub fn mul_vec(&self, v: &Vec3<S>) -> Vec3<S> {
        let r = |i: usize| self.m[i][0] * v.x + self.m[i][1] * v.y + self.m[i][2] * v.z;
        Vec3::new(r(0), r(1), r(2))
    }
    /// `selfᵀ · v`.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: &Vec3<S>) -> Vec3<S> {
        let c = |j: usize| self.m[0][j] * v.x + self.m[1][j] * v.y + self.m[2][j] * v.z;
        Vec3::new(c(0), c(1), c(2))
    }
    /// `self · c` for a constant vector `c`.
    #[inline(always)]
    pub fn mul_const_vec(&self, c: &Vec3<f64>) -> Vec3<S> {
        let r = |i: usize| self.m[i][0] * c.x + self.m[i][1] * c.y + self.m[i][2] * c.z;
        Vec3::new(r(0), r(1), r(2))
    }
}

impl Mat3<f64> {
    pub const fn c(m: [[f64; 3]; 3]) -> Self {
        Self { m }
    }
    /// `c · v` for a constant matrix `c` and a moving vector `v`.
    #[inline(always)]
    pub fn apply<S: Scalar>(&self, v: &Vec3<S>) -> Vec3<S> {
        let r = |i: usize| v.x * self.m[i][0] + v.y * self.m[i][1] + v.z * self.m[i][2];
        Vec3::new(r(0), r(1), r(2))
    }
    /// `cᵀ · v` for a constant matrix `c` and a moving vector `v`.
    #[inline(always)]
    pub fn apply_transpose<S: Scalar>(&self, v: &Vec3<S>) -> Vec3<S> {
        let c = |j: usize| v.x * self.m[0][j] + v.y * self.m[1][j] + v.z * self.m[2][j];
        Vec3::new(c(0), c(1), c(2))
    }
    pub fn transpose(&self) -> Self {
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = self.m[j][i];
            }
        }
        Self { m }
    }
    pub fn matmul(&self, o: &Self) -> Self {
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = (0..3).map(|k| self.m[i][k] * o.m[k][j]).sum();
            }
        }
        Self { m }
    }
    pub fn add(&self, o: &Self) -> Self {
        let mut m = self.m;
        for (row, orow) in m.iter_mut().zip(&o.m) {
            for (e, oe) in row.iter_mut().zip(orow) {
                *e += oe;
            }
        }
        Self { m }
    }
    pub fn scaled(&self, s: f64) -> Self {
        let mut m = self.m;
        for row in &mut m {
            for e in row {
                *e *= s;
            }
        }
        Self { m }
    }
    pub fn trace(&self) -> f64 {
        self.m[0][0] + self.m[1][1] + self.m[2][2]
    }
    /// URDF roll-pitch-yaw: `Rz(yaw) · Ry(pitch) · Rx(roll)`.
    pub fn from_rpy(rpy: [f64; 3]) -> Self {
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        Self::c([
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ])
    }
    /// Rotation by `angle` about the unit `axis` (Rodrigues).
    pub fn from_axis_angle(axis: &Vec3<f64>, angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        let k = Self::skew(axis);
        Self::identity()
            .add(&k.scaled(s))
            .add(&k.matmul(&k).scaled(1.0 - c))
    }
    /// `[v]×`, the cross-product matrix.
    pub fn skew(v: &Vec3<f64>) -> Self {
        Self::c([[0.0, -v.z, v.y], [v.z, 0.0, -v.x], [-v.y, v.x, 0.0]])
    }
    /// A rotation whose third column is the unit `axis` (so it maps the z axis onto `axis`);
    /// the identity for `axis = z`.
    pub fn aligning_z_to(axis: &Vec3<f64>) -> Self {
        let helper = if axis.x.abs() < 0.9 {
            Vec3::c(1.0, 0.0, 0.0)
        } else {
            Vec3::c(0.0, 1.0, 0.0)
        };
        let u = helper - axis.scale_const(helper.dot(axis));
        let u = u.scale_const(1.0 / u.norm());
        let w = axis.cross(&u);
        Self::c([[u.x, w.x, axis.x], [u.y, w.y, axis.y], [u.z, w.z, axis.z]])
    }
    /// `[[a,b,c],[b,d,e],[c,e,f]]` from the six URDF inertia entries.
    pub fn symmetric(ixx: f64, ixy: f64, ixz: f64, iyy: f64, iyz: f64, izz: f64) -> Self {
        Self::c([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    }
}

/// A rigid transform `parent_from_child`: `x_parent = rotation · x_child + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub rotation: Mat3<f64>,
    pub translation: Vec3<f64>,
}

impl Transform {
    pub fn identity() -> Self {
        Self {
            rotation: Mat3::identity(),
            translation: Vec3::zero(),
        }
    }
    /// A URDF `<origin xyz rpy>`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self {
            rotation: Mat3::from_rpy(rpy),
            translation: Vec3::from_array(xyz),
        }
    }
    /// `self ∘ other` (apply `other` first).
    pub fn compose(&self, other: &Self) -> Self {
        Self {
            rotation: self.rotation.matmul(&other.rotation),
            translation: self.rotation.apply(&other.translation) + self.translation,
        }
    }
    pub fn transform_point(&self, p: &Vec3<f64>) -> Vec3<f64> {
        self.rotation.apply(p) + self.translation
    }
}
