//! The immutable robot model: bodies (one per movable joint), joints and frames.

use crate::error::DynamicsError;
use crate::spatial::{Force, Inertia, Motion, OriginInertia, Se3};
use nalgebra::{Dim, Matrix3, Vector3};

/// Standard gravity used by default: `(0, 0, −9.81)` m/s² in the world frame.
pub const STANDARD_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// The kind of a movable one-degree-of-freedom joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation along the axis (URDF `prismatic`).
    Prismatic,
}

/// A movable joint: the connection of a body to its parent.
///
/// # Frames
///
/// `placement` is the pose of the joint frame in the parent body's frame at `q = 0` (the URDF
/// `<origin>`); the child body's frame is the joint frame moved by `q` about/along `axis`
/// (a unit vector in the joint frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The joint's name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Pose of the joint frame in the parent body frame at `q = 0`.
    pub placement: Se3,
    /// Lower position limit (rad or m), `-inf` if none.
    pub lower: f64,
    /// Upper position limit (rad or m), `+inf` if none.
    pub upper: f64,
    /// Index of the joint's coordinate in `q`.
    pub idx_q: usize,
    /// Index of the joint's coordinate in `v`.
    pub idx_v: usize,
    /// `Some((k, sign))` if `axis = sign · e_k` (a coordinate axis): a faster joint transform.
    pub(crate) aligned: Option<(usize, f64)>,
}

impl Joint {
    /// The joint's motion subspace `S` (a unit twist in the child body frame): `(0, axis)` for a
    /// revolute joint, `(axis, 0)` for a prismatic one (Featherstone 2008, table 4.1).
    #[inline]
    pub fn motion_subspace(&self) -> Motion {
        match self.kind {
            JointKind::Revolute => Motion::new(Vector3::zeros(), self.axis),
            JointKind::Prismatic => Motion::new(self.axis, Vector3::zeros()),
        }
    }

    /// `Sᵀ f`: the component of the force `f` (in the child body frame) along the joint's
    /// motion subspace, without multiplying the zero half of `S`.
    #[inline(always)]
    pub(crate) fn subspace_dot(&self, f: &Force) -> f64 {
        match self.kind {
            JointKind::Revolute => self.axis.dot(&f.angular),
            JointKind::Prismatic => self.axis.dot(&f.linear),
        }
    }

    /// `Some((k, ±1))` if the unit axis is `±e_k` exactly.
    pub(crate) fn aligned_axis(axis: &Vector3<f64>) -> Option<(usize, f64)> {
        (0..3).find_map(|k| {
            let others_zero = (0..3).all(|i| i == k || axis[i] == 0.0);
            (others_zero && axis[k].abs() == 1.0).then_some((k, axis[k]))
        })
    }

    /// `X_λi(q) = placement · X_JC(q)`: pose of the child body frame in the parent body frame
    /// (Featherstone 2008, sec. 4.1), computed without a general 4×4 product.
    #[inline(always)]
    pub fn parent_to_child(&self, q: f64) -> Se3 {
        let p = &self.placement;
        match self.kind {
            JointKind::Prismatic => {
                Se3::new(p.rotation, p.translation + p.rotation * (self.axis * q))
            }
            JointKind::Revolute => match self.aligned {
                Some((k, sign)) => {
                    // R_λi = R_p R_k(sign q): the column k is kept, the other two turn.
                    let (s, c) = (sign * q).sin_cos();
                    let col = |n: usize| p.rotation.column(n).into_owned();
                    let (ck, ci, cj) = (col(k), col((k + 1) % 3), col((k + 2) % 3));
                    let (ni, nj) = (ci * c + cj * s, cj * c - ci * s);
                    let columns = match k {
                        0 => [ck, ni, nj],
                        1 => [nj, ck, ni],
                        _ => [ni, nj, ck],
                    };
                    Se3::new(Matrix3::from_columns(&columns), p.translation)
                }
                None => Se3::new(
                    p.rotation * Se3::rotation_about(&self.axis, q),
                    p.translation,
                ),
            },
        }
    }

    /// The joint transform `X_JC(q)`: pose of the child body frame in the joint frame.
    #[inline]
    pub fn joint_transform(&self, q: f64) -> Se3 {
        match self.kind {
            JointKind::Revolute => Se3::new(Se3::rotation_about(&self.axis, q), Vector3::zeros()),
            JointKind::Prismatic => Se3::new(nalgebra::Matrix3::identity(), self.axis * q),
        }
    }
}

/// A rigid body of the dynamics: the child link of a movable joint with every link attached to
/// it by fixed joints merged in.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name of the link that defines the body frame.
    pub link: String,
    /// Parent body, `None` for a body attached to the fixed base.
    pub parent: Option<usize>,
    /// The joint connecting the body to its parent.
    pub joint: Joint,
    /// Spatial inertia in the body frame (fixed-joint children included).
    pub inertia: Inertia,
}

/// What a frame marks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameKind {
    /// A URDF link frame.
    Link,
    /// The frame of a fixed joint (a tool or sensor frame).
    FixedJoint,
    /// The frame of a movable joint (coincides with its child link frame).
    Joint,
}

/// A named frame rigidly attached to a body or to the fixed base.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The frame's name (link or joint name).
    pub name: String,
    /// What the frame marks.
    pub kind: FrameKind,
    /// The body it is attached to, `None` for the fixed base.
    pub body: Option<usize>,
    /// Pose of the frame in the body frame (or in the world frame for the base).
    pub placement: Se3,
}

/// The index of a frame in a [`RobotModel`], obtained by [`RobotModel::frame_id`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FrameId(pub(crate) usize);

impl FrameId {
    /// The frame's index in [`RobotModel::frames`].
    pub fn index(self) -> usize {
        self.0
    }
}

/// An immutable description of a fixed-base robot: a kinematic tree of rigid bodies connected
/// by revolute and prismatic joints, with named frames.
///
/// Generic over the joint-space dimension `D`: `Const<N>` (stack storage for every joint-space
/// vector and matrix) or `Dyn` (size known at run time). Build it with
/// [`crate::ModelBuilder`] or from a URDF file ([`crate::urdf`]); allocate its workspace once
/// with [`crate::RobotData::new`].
///
/// # Frames
///
/// The world frame is the frame of the root link. Bodies are numbered in depth-first order from
/// the root, children in the order their joints appear in the description, so a parent always
/// comes before its children; joint `i` drives body `i` and coordinate `q[i]`.
///
/// `nq` (configuration size) and `nv` (velocity size) are kept apart in the API; they are equal
/// here because every supported joint has one coordinate and there is no floating base.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel<D: Dim> {
    pub(crate) name: String,
    pub(crate) dim: D,
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) subtree_end: Vec<usize>,
    pub(crate) gravity: Vector3<f64>,
    /// Whether frame `k`'s placement in its body is exactly the identity.
    pub(crate) frame_is_body: Vec<bool>,
    /// `Some(j)` if frame `k` has exactly the body and placement of an earlier frame `j`
    /// (a fixed joint's frame and its child link's frame): its pose is copied, not recomputed.
    pub(crate) frame_alias: Vec<Option<usize>>,
    /// Whether the bodies form one serial chain (body `i`'s parent is `i − 1`).
    pub(crate) is_chain: bool,
    /// Each body's inertia in origin form in its own frame (the CRBA's starting composites).
    pub(crate) inertia_origin: Vec<OriginInertia>,
}

impl<D: Dim> RobotModel<D> {
    pub(crate) fn from_parts(
        name: String,
        bodies: Vec<Body>,
        frames: Vec<Frame>,
    ) -> Result<Self, DynamicsError> {
        let n = bodies.len();
        if let Some(type_dim) = D::try_to_usize()
            && type_dim != n
        {
            return Err(DynamicsError::DimensionMismatch {
                type_dim,
                robot_dofs: n,
            });
        }
        let mut subtree_end: Vec<usize> = (1..=n).collect();
        for i in (0..n).rev() {
            if let Some(p) = bodies[i].parent {
                subtree_end[p] = subtree_end[p].max(subtree_end[i]);
            }
        }
        let frame_is_body = frames
            .iter()
            .map(|f| f.placement == Se3::identity())
            .collect();
        let frame_alias = frames
            .iter()
            .enumerate()
            .map(|(k, f)| {
                frames[..k]
                    .iter()
                    .position(|e| e.body == f.body && e.placement == f.placement)
            })
            .collect();
        let is_chain = bodies
            .iter()
            .enumerate()
            .all(|(i, b)| b.parent == i.checked_sub(1));
        let inertia_origin = bodies
            .iter()
            .map(|b| OriginInertia::from_inertia(&b.inertia, &Se3::identity()))
            .collect();
        Ok(Self {
            inertia_origin,
            frame_is_body,
            frame_alias,
            is_chain,
            name,
            dim: D::from_usize(n),
            nq: n,
            nv: n,
            bodies,
            frames,
            subtree_end,
            gravity: Vector3::from(STANDARD_GRAVITY),
        })
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Size of the configuration vector `q`.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Size of the velocity vector `v` (and of accelerations and torques).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// The joint-space dimension as a nalgebra dimension value (for allocating vectors).
    pub fn dim(&self) -> D {
        self.dim
    }

    /// The bodies in depth-first order; body `i` is driven by joint `i`.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// All frames (links, fixed joints, movable joints).
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// The movable joints' names in coordinate order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.bodies.iter().map(|b| b.joint.name.as_str())
    }

    /// Index (in `q`) of the movable joint with this name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.joint.name == name)
    }

    /// Gravity in the world frame, m/s² (default `(0, 0, −9.81)`).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The same model with another gravity vector (world frame, m/s²).
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> Self {
        self.gravity = gravity;
        self
    }

    /// Total mass of the moving bodies (the fixed base's links are not counted), kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }

    /// One past the last body of the subtree rooted at body `i` (the subtree is the
    /// contiguous range `i..subtree_end(i)` thanks to the depth-first numbering).
    pub fn subtree_end(&self, i: usize) -> usize {
        self.subtree_end[i]
    }

    /// Whether body `a` is `b` or one of its ancestors.
    #[inline]
    pub fn is_ancestor_or_self(&self, a: usize, b: usize) -> bool {
        a <= b && b < self.subtree_end[a]
    }

    /// The frame with this name (the first one if a link and a joint share it).
    ///
    /// # Errors
    ///
    /// [`DynamicsError::UnknownFrame`], listing every valid frame name.
    pub fn frame_id(&self, name: &str) -> Result<FrameId, DynamicsError> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .map(FrameId)
            .ok_or_else(|| DynamicsError::UnknownFrame {
                name: name.to_owned(),
                valid: self.frames.iter().map(|f| f.name.clone()).collect(),
            })
    }

    /// The frame with this id.
    ///
    /// # Errors
    ///
    /// [`DynamicsError::InvalidFrameId`] if the id is not one of this model's.
    pub fn frame(&self, id: FrameId) -> Result<&Frame, DynamicsError> {
        self.frames.get(id.0).ok_or(DynamicsError::InvalidFrameId {
            id: id.0,
            count: self.frames.len(),
        })
    }

    /// Converts the model to the run-time-sized dimension `Dyn` (same bodies and frames).
    pub fn to_dyn(&self) -> RobotModel<nalgebra::Dyn> {
        RobotModel {
            name: self.name.clone(),
            dim: nalgebra::Dyn(self.nv),
            nq: self.nq,
            nv: self.nv,
            bodies: self.bodies.clone(),
            frames: self.frames.clone(),
            subtree_end: self.subtree_end.clone(),
            gravity: self.gravity,
            frame_is_body: self.frame_is_body.clone(),
            frame_alias: self.frame_alias.clone(),
            is_chain: self.is_chain,
            inertia_origin: self.inertia_origin.clone(),
        }
    }

    /// Converts the model to a compile-time dimension `Const<N>`.
    ///
    /// # Errors
    ///
    /// [`DynamicsError::DimensionMismatch`] if `N` differs from the number of joints.
    pub fn to_const<const N: usize>(
        &self,
    ) -> Result<RobotModel<nalgebra::Const<N>>, DynamicsError> {
        let mut m = RobotModel::<nalgebra::Const<N>>::from_parts(
            self.name.clone(),
            self.bodies.clone(),
            self.frames.clone(),
        )?;
        m.gravity = self.gravity;
        Ok(m)
    }

    /// Checks that a vector argument has length `nq` (`dimension = "nq"`) or `nv`.
    #[inline]
    pub(crate) fn check(
        &self,
        argument: &'static str,
        dimension: &'static str,
        found: usize,
    ) -> Result<(), DynamicsError> {
        let expected = if dimension == "nq" { self.nq } else { self.nv };
        if found == expected {
            Ok(())
        } else {
            Err(DynamicsError::WrongSize {
                argument,
                dimension,
                expected,
                found,
            })
        }
    }
}
