//! `phorce.Model`: a robot from a URDF and its rigid-body algorithms (phorce-dynamics).

use std::path::PathBuf;

use nalgebra::{DVector, Dyn};
use numpy::{PyArray1, PyArray2};
use phorce_dynamics::algorithms::{self, ReferenceFrame};
use phorce_dynamics::{FrameId, RobotData, RobotModel, urdf};
use pyo3::prelude::*;

use crate::array::{Array1, ArrayOf2, matrix, read_into, vector};
use crate::errors::{bad_input, guard};

/// A robot model loaded from a URDF (links, joints, inertias; gravity (0, 0, −9.81) m/s²),
/// with a workspace for its algorithms.
///
/// Coordinates are in the URDF's depth-first joint order (`joint_names`); every array is
/// `float64`; Jacobians are world-aligned, linear rows first. Each method checks the sizes
/// and the finiteness of its arguments and raises `BadInputError` with the message of
/// `phorce model --samples` (`wrong size for q: expected nq = 7, got 6`).
#[pyclass(module = "phorce._native")]
pub struct Model {
    pub(crate) model: RobotModel<Dyn>,
    data: RobotData<Dyn>,
    frame: FrameId,
    q: DVector<f64>,
    qd: DVector<f64>,
    x: DVector<f64>,
}

impl Model {
    /// The model of `path` regulating (reporting) `ee_frame`, default the last frame.
    /// An unknown `ee_frame` is named with the file and the argument, as the CLI names it
    /// with its `--ee` option (`"{path} (ee_frame): unknown frame ..."`).
    pub(crate) fn load(path: &PathBuf, ee_frame: Option<&str>) -> PyResult<Self> {
        let model = urdf::load_file::<Dyn>(path).map_err(bad_input)?;
        if let Some(name) = ee_frame {
            model
                .frame_id(name)
                .map_err(|e| bad_input(format!("{} (ee_frame): {e}", path.display())))?;
        }
        Self::with_model(model, ee_frame)
    }

    fn with_model(model: RobotModel<Dyn>, ee_frame: Option<&str>) -> PyResult<Self> {
        let frame = match ee_frame {
            Some(name) => model.frame_id(name).map_err(bad_input)?,
            None => model
                .frame_id(&model.frames()[model.frames().len() - 1].name)
                .map_err(bad_input)?,
        };
        let n = model.nv();
        Ok(Self {
            data: RobotData::new(&model),
            model,
            frame,
            q: DVector::zeros(n),
            qd: DVector::zeros(n),
            x: DVector::zeros(n),
        })
    }

    fn frame_of(&self, frame: Option<&str>) -> PyResult<FrameId> {
        match frame {
            None => Ok(self.frame),
            Some(name) => self.model.frame_id(name).map_err(bad_input),
        }
    }

    fn read_q(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        read_into(q, "q", "nq", self.q.as_mut_slice())
    }

    fn read_q_qd(&mut self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<()> {
        read_into(q, "q", "nq", self.q.as_mut_slice())?;
        read_into(qd, "qd", "nv", self.qd.as_mut_slice())
    }
}

#[pymethods]
impl Model {
    /// Loads the URDF at `path`; `ee_frame` (a link or fixed-joint frame) is the default frame
    /// of `fk` and `jacobian` (default: the last frame in depth-first order).
    ///
    /// Raises `BadInputError` for a missing or malformed file, an unsupported joint, an
    /// unknown frame (the message lists the valid ones).
    #[staticmethod]
    #[pyo3(signature = (path, ee_frame=None))]
    fn from_urdf(path: PathBuf, ee_frame: Option<&str>) -> PyResult<Self> {
        guard(|| Self::load(&path, ee_frame))
    }

    /// Parses the URDF text `xml` (`source_name` names it in errors); as `from_urdf`.
    #[staticmethod]
    #[pyo3(signature = (xml, ee_frame=None, source_name="<string>"))]
    fn from_urdf_string(xml: &str, ee_frame: Option<&str>, source_name: &str) -> PyResult<Self> {
        guard(|| {
            let model = urdf::parse_str::<Dyn>(xml, source_name).map_err(bad_input)?;
            Self::with_model(model, ee_frame)
        })
    }

    /// The robot's name (the URDF's `<robot name>`).
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_owned()
    }

    /// Number of position coordinates.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// Number of velocity coordinates.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// The movable joints, in coordinate order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names().map(str::to_owned).collect()
    }

    /// Every frame (links, fixed joints, joints).
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// The default frame of `fk` and `jacobian`.
    #[getter]
    fn ee_frame(&self) -> String {
        self.model.frames()[self.frame.index()].name.clone()
    }

    /// The total mass of the moving bodies [kg].
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// Lower and upper joint limits [rad or m] (±inf where the URDF gives none), shape (2, nv).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.model.nv();
        let m = nalgebra::DMatrix::from_fn(2, n, |r, c| {
            let j = &self.model.bodies()[c].joint;
            if r == 0 { j.lower } else { j.upper }
        });
        matrix(py, &m)
    }

    /// Forward kinematics: `(p, R)`, the position [m] (3,) and rotation (3, 3) of `frame`
    /// (default `ee_frame`) in the world frame at `q`.
    #[pyo3(signature = (q, frame=None))]
    fn fk<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&str>,
    ) -> PyResult<(Array1<'py>, ArrayOf2<'py>)> {
        guard(|| {
            let f = self.frame_of(frame)?;
            self.read_q(q)?;
            algorithms::forward_kinematics(&self.model, &mut self.data, &self.q)
                .map_err(bad_input)?;
            let x = self.data.frame_placement(f);
            Ok((
                vector(py, x.translation.as_slice()),
                matrix(py, &x.rotation),
            ))
        })
    }

    /// The frame Jacobian (6, nv) of `frame` (default `ee_frame`) at `q`: world-aligned
    /// (the twist of the frame's origin in world axes), linear rows first.
    #[pyo3(signature = (q, frame=None))]
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            let f = self.frame_of(frame)?;
            self.read_q(q)?;
            let j = algorithms::frame_jacobian(
                &self.model,
                &mut self.data,
                &self.q,
                f,
                ReferenceFrame::WorldAligned,
            )
            .map_err(bad_input)?;
            Ok(matrix(py, j))
        })
    }

    /// The joint-space inertia matrix `M(q)` (nv, nv) by the composite-rigid-body algorithm.
    #[allow(non_snake_case)]
    fn M<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            self.read_q(q)?;
            let m = algorithms::crba(&self.model, &mut self.data, &self.q).map_err(bad_input)?;
            Ok(matrix(py, m))
        })
    }

    /// The Coriolis matrix `C(q, q̇)` (nv, nv), the one with `Ṁ − 2C` skew-symmetric
    /// (Christoffel symbols of the first kind).
    #[allow(non_snake_case)]
    fn C<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(|| {
            self.read_q_qd(q, qd)?;
            let c = algorithms::coriolis_matrix(&self.model, &mut self.data, &self.q, &self.qd)
                .map_err(bad_input)?;
            Ok(matrix(py, c))
        })
    }

    /// The gravity torque `g(q)` (nv,) (the torque that holds the robot at rest).
    fn g<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(|| {
            self.read_q(q)?;
            let g = algorithms::gravity(&self.model, &mut self.data, &self.q).map_err(bad_input)?;
            Ok(vector(py, g.as_slice()))
        })
    }

    /// The velocity-product torque `c = C(q, q̇) q̇` (nv,) (RNEA at zero acceleration and
    /// zero gravity).
    fn c<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(|| {
            self.read_q_qd(q, qd)?;
            let g = algorithms::gravity(&self.model, &mut self.data, &self.q)
                .map_err(bad_input)?
                .clone_owned();
            self.x.copy_from(&g);
            let nle = algorithms::nonlinear_effects(&self.model, &mut self.data, &self.q, &self.qd)
                .map_err(bad_input)?;
            let c = nle - &self.x;
            Ok(vector(py, c.as_slice()))
        })
    }

    /// The nonlinear effects `C(q, q̇) q̇ + g(q)` (nv,) (MuJoCo's `qfrc_bias`).
    fn nonlinear_effects<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(|| {
            self.read_q_qd(q, qd)?;
            let nle = algorithms::nonlinear_effects(&self.model, &mut self.data, &self.q, &self.qd)
                .map_err(bad_input)?;
            Ok(vector(py, nle.as_slice()))
        })
    }

    /// Inverse dynamics by the recursive Newton-Euler algorithm:
    /// `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` (nv,).
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(|| {
            self.read_q_qd(q, qd)?;
            read_into(qdd, "qdd", "nv", self.x.as_mut_slice())?;
            let tau = algorithms::rnea(&self.model, &mut self.data, &self.q, &self.qd, &self.x)
                .map_err(bad_input)?;
            Ok(vector(py, tau.as_slice()))
        })
    }

    /// Forward dynamics by the articulated-body algorithm: `q̈ = M(q)⁻¹(τ − C(q, q̇) q̇ −
    /// g(q))` (nv,).
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(|| {
            self.read_q_qd(q, qd)?;
            read_into(tau, "tau", "nv", self.x.as_mut_slice())?;
            let qdd = algorithms::aba(&self.model, &mut self.data, &self.q, &self.qd, &self.x)
                .map_err(bad_input)?;
            Ok(vector(py, qdd.as_slice()))
        })
    }

    /// The kinetic energy `½ q̇ᵀ M(q) q̇` [J].
    fn kinetic_energy(&mut self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<f64> {
        guard(|| {
            self.read_q_qd(q, qd)?;
            algorithms::kinetic_energy(&self.model, &mut self.data, &self.q, &self.qd)
                .map_err(bad_input)
        })
    }

    /// The gravitational potential energy `V(q)` [J] (its gradient is `g(q)`).
    fn potential_energy(&mut self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        guard(|| {
            self.read_q(q)?;
            algorithms::potential_energy(&self.model, &mut self.data, &self.q).map_err(bad_input)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(name={:?}, nv={}, ee_frame={:?})",
            self.model.name(),
            self.model.nv(),
            self.ee_frame()
        )
    }
}
