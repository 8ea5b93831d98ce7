//! Building a [`RobotModel`] from links and joints (by hand or from a URDF).

use crate::error::DynamicsError;
use crate::model::{Body, Frame, FrameKind, Joint, JointKind, RobotModel};
use crate::spatial::{Inertia, Se3};
use nalgebra::{Dim, Vector3};
use std::collections::HashMap;

/// The type of a joint in a description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Rotation about the axis.
    Revolute,
    /// Translation along the axis.
    Prismatic,
    /// Rigid connection: the child is merged into the parent body for the dynamics, its frame
    /// is kept.
    Fixed,
}

/// A joint of a description, as in a URDF `<joint>`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// The joint's name.
    pub name: String,
    /// Its type.
    pub joint_type: JointType,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint (and child link) frame in the parent link frame at `q = 0`.
    pub origin: Se3,
    /// Axis in the joint frame (normalised when the model is built; ignored for fixed joints).
    pub axis: Vector3<f64>,
    /// Lower position limit, `-inf` if none.
    pub lower: f64,
    /// Upper position limit, `+inf` if none.
    pub upper: f64,
}

/// A single-use builder of a [`RobotModel`]: add links (with their inertia in the link frame)
/// and joints, then [`ModelBuilder::build`] checks that they form one tree and numbers the
/// bodies depth-first from the root, children in the order their joints were added.
///
/// # Example
///
/// ```
/// use nalgebra::{Const, Matrix3, Vector3};
/// use phorce_dynamics::{ModelBuilder, spatial::{Inertia, Se3}};
///
/// let rod = Inertia::new(1.0, Vector3::new(0.0, 0.0, 0.25), Matrix3::identity() * 0.01);
/// let model = ModelBuilder::new("pendulum")
///     .link("base", Inertia::zero())
///     .link("rod", rod)
///     .revolute("hinge", "base", "rod", Se3::identity(), Vector3::y())
///     .build::<Const<1>>()
///     .unwrap();
/// assert_eq!(model.nv(), 1);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelBuilder {
    name: String,
    links: Vec<(String, Inertia)>,
    joints: Vec<JointSpec>,
}

impl ModelBuilder {
    /// A builder for a robot with this name.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            links: Vec::new(),
            joints: Vec::new(),
        }
    }

    /// Adds a link with its spatial inertia expressed in the link frame.
    pub fn link(mut self, name: impl Into<String>, inertia: Inertia) -> Self {
        self.links.push((name.into(), inertia));
        self
    }

    /// Adds a joint.
    pub fn joint(mut self, spec: JointSpec) -> Self {
        self.joints.push(spec);
        self
    }

    fn simple(
        self,
        name: &str,
        joint_type: JointType,
        parent: &str,
        child: &str,
        origin: Se3,
        axis: Vector3<f64>,
    ) -> Self {
        self.joint(JointSpec {
            name: name.to_owned(),
            joint_type,
            parent: parent.to_owned(),
            child: child.to_owned(),
            origin,
            axis,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
        })
    }

    /// Adds a revolute joint without limits.
    pub fn revolute(
        self,
        name: &str,
        parent: &str,
        child: &str,
        origin: Se3,
        axis: Vector3<f64>,
    ) -> Self {
        self.simple(name, JointType::Revolute, parent, child, origin, axis)
    }

    /// Adds a prismatic joint without limits.
    pub fn prismatic(
        self,
        name: &str,
        parent: &str,
        child: &str,
        origin: Se3,
        axis: Vector3<f64>,
    ) -> Self {
        self.simple(name, JointType::Prismatic, parent, child, origin, axis)
    }

    /// Adds a fixed joint.
    pub fn fixed(self, name: &str, parent: &str, child: &str, origin: Se3) -> Self {
        self.simple(name, JointType::Fixed, parent, child, origin, Vector3::x())
    }

    /// Checks the description and builds the model.
    ///
    /// # Errors
    ///
    /// Duplicate names, joints naming unknown links, a link with two parent joints, a graph
    /// that is not one tree, invalid axes or inertias, and `Const<N>` with `N` different from
    /// the number of movable joints; each error names the element at fault.
    pub fn build<D: Dim>(self) -> Result<RobotModel<D>, DynamicsError> {
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, (name, inertia)) in self.links.iter().enumerate() {
            if link_index.insert(name.as_str(), i).is_some() {
                return Err(DynamicsError::DuplicateName {
                    element: "link",
                    name: name.clone(),
                });
            }
            check_inertia(name, inertia)?;
        }
        let mut joint_names: HashMap<&str, ()> = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; self.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); self.links.len()];
        for (j, spec) in self.joints.iter().enumerate() {
            if joint_names.insert(spec.name.as_str(), ()).is_some() {
                return Err(DynamicsError::DuplicateName {
                    element: "joint",
                    name: spec.name.clone(),
                });
            }
            let find = |role: &'static str, link: &str| {
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| DynamicsError::UnknownLink {
                        joint: spec.name.clone(),
                        role,
                        link: link.to_owned(),
                    })
            };
            let p = find("parent", &spec.parent)?;
            let c = find("child", &spec.child)?;
            if let Some(first) = parent_joint[c] {
                return Err(DynamicsError::MultipleParents {
                    link: spec.child.clone(),
                    first: self.joints[first].name.clone(),
                    second: spec.name.clone(),
                });
            }
            parent_joint[c] = Some(j);
            children[p].push(j);
            if spec.joint_type != JointType::Fixed {
                let n = spec.axis.norm();
                if !(n.is_finite() && n > 0.0) {
                    return Err(DynamicsError::InvalidAxis {
                        joint: spec.name.clone(),
                        axis: [spec.axis.x, spec.axis.y, spec.axis.z],
                    });
                }
            }
        }
        let roots: Vec<usize> = (0..self.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                return Err(DynamicsError::NotATree {
                    reason: if self.links.is_empty() {
                        "it has no links".to_owned()
                    } else {
                        "every link has a parent (a cycle)".to_owned()
                    },
                });
            }
            many => {
                let names: Vec<&str> = many.iter().map(|&l| self.links[l].0.as_str()).collect();
                return Err(DynamicsError::NotATree {
                    reason: format!("several root links: {}", names.join(", ")),
                });
            }
        };

        let mut bodies: Vec<Body> = Vec::new();
        let mut frames: Vec<Frame> = vec![Frame {
            name: self.links[root].0.clone(),
            kind: FrameKind::Link,
            body: None,
            placement: Se3::identity(),
        }];
        let mut seen = vec![false; self.links.len()];
        seen[root] = true;
        self.visit(
            root,
            None,
            Se3::identity(),
            &children,
            &link_index,
            &mut bodies,
            &mut frames,
            &mut seen,
        );
        if let Some(l) = seen.iter().position(|s| !s) {
            return Err(DynamicsError::NotATree {
                reason: format!(
                    "link `{}` is not connected to the root `{}`",
                    self.links[l].0, self.links[root].0
                ),
            });
        }
        RobotModel::from_parts(self.name, bodies, frames)
    }

    #[allow(clippy::too_many_arguments)]
    fn visit(
        &self,
        link: usize,
        body: Option<usize>,
        x_body_link: Se3,
        children: &[Vec<usize>],
        link_index: &HashMap<&str, usize>,
        bodies: &mut Vec<Body>,
        frames: &mut Vec<Frame>,
        seen: &mut [bool],
    ) {
        for &j in &children[link] {
            let spec = &self.joints[j];
            let child = link_index[spec.child.as_str()];
            seen[child] = true;
            let (child_name, child_inertia) = (&self.links[child].0, self.links[child].1);
            let x = x_body_link * spec.origin;
            match spec.joint_type {
                JointType::Fixed => {
                    frames.push(Frame {
                        name: spec.name.clone(),
                        kind: FrameKind::FixedJoint,
                        body,
                        placement: x,
                    });
                    frames.push(Frame {
                        name: child_name.clone(),
                        kind: FrameKind::Link,
                        body,
                        placement: x,
                    });
                    if let Some(b) = body {
                        let merged = bodies[b].inertia.combined(&child_inertia.transformed(&x));
                        bodies[b].inertia = merged;
                    }
                    self.visit(child, body, x, children, link_index, bodies, frames, seen);
                }
                JointType::Revolute | JointType::Prismatic => {
                    let b = bodies.len();
                    let kind = if spec.joint_type == JointType::Revolute {
                        JointKind::Revolute
                    } else {
                        JointKind::Prismatic
                    };
                    let axis = spec.axis.normalize();
                    bodies.push(Body {
                        link: child_name.clone(),
                        parent: body,
                        joint: Joint {
                            name: spec.name.clone(),
                            kind,
                            axis,
                            aligned: Joint::aligned_axis(&axis),
                            placement: x,
                            lower: spec.lower,
                            upper: spec.upper,
                            idx_q: b,
                            idx_v: b,
                        },
                        inertia: child_inertia,
                    });
                    frames.push(Frame {
                        name: spec.name.clone(),
                        kind: FrameKind::Joint,
                        body: Some(b),
                        placement: Se3::identity(),
                    });
                    frames.push(Frame {
                        name: child_name.clone(),
                        kind: FrameKind::Link,
                        body: Some(b),
                        placement: Se3::identity(),
                    });
                    self.visit(
                        child,
                        Some(b),
                        Se3::identity(),
                        children,
                        link_index,
                        bodies,
                        frames,
                        seen,
                    );
                }
            }
        }
    }
}

fn check_inertia(link: &str, i: &Inertia) -> Result<(), DynamicsError> {
    let bad = |reason: String| {
        Err(DynamicsError::InvalidInertia {
            link: link.to_owned(),
            reason,
        })
    };
    if !(i.mass.is_finite() && i.mass >= 0.0) {
        return bad(format!("mass {} must be finite and non-negative", i.mass));
    }
    if !i.com.iter().all(|x| x.is_finite()) || !i.inertia_com.iter().all(|x| x.is_finite()) {
        return bad("centre of mass and inertia must be finite".to_owned());
    }
    if (i.inertia_com - i.inertia_com.transpose()).abs().max()
        > 1e-12 * (1.0 + i.inertia_com.abs().max())
    {
        return bad("rotational inertia must be symmetric".to_owned());
    }
    Ok(())
}
