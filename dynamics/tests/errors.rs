//! Every bad input fails cleanly with a typed error whose message names what is wrong:
//! argument sizes, frames, model descriptions (builder and URDF).

use nalgebra::{Const, DMatrix, DVector, Dyn, Matrix3, OMatrix, U6, Vector3};
use phorce_dynamics::{
    DynamicsError, FixedPointOptions, FlexibleJointModel, JointKind, ModelBuilder, RobotData,
    RobotModel, algorithms as alg,
    algorithms::ReferenceFrame,
    spatial::{Inertia, Se3},
    urdf,
};

fn lwr3() -> RobotModel<Dyn> {
    urdf::load_file(format!(
        "{}/../models/lwr3.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn msg<T: std::fmt::Debug>(r: Result<T, DynamicsError>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn wrong_argument_sizes_name_argument_expected_and_found() {
    let model = lwr3();
    let mut d = RobotData::new(&model);
    let (ok, short, long) = (DVector::zeros(7), DVector::zeros(6), DVector::zeros(8));
    let f = model.frame_id("lwr3_ee").unwrap();
    let expect_v = "wrong size for v: expected nv = 7, got 6";
    assert_eq!(
        msg(alg::forward_kinematics(&model, &mut d, &short)),
        "wrong size for q: expected nq = 7, got 6"
    );
    assert_eq!(
        msg(alg::forward_kinematics_joints(&model, &mut d, &long)),
        "wrong size for q: expected nq = 7, got 8"
    );
    assert_eq!(
        msg(alg::forward_kinematics_velocity(
            &model, &mut d, &ok, &short
        )),
        expect_v
    );
    assert_eq!(msg(alg::rnea(&model, &mut d, &ok, &short, &ok)), expect_v);
    assert_eq!(
        msg(alg::rnea(&model, &mut d, &ok, &ok, &long)),
        "wrong size for a: expected nv = 7, got 8"
    );
    assert_eq!(
        msg(alg::rnea(&model, &mut d, &long, &ok, &ok)),
        "wrong size for q: expected nq = 7, got 8"
    );
    assert_eq!(
        msg(alg::nonlinear_effects(&model, &mut d, &ok, &short)),
        expect_v
    );
    assert_eq!(
        msg(alg::gravity(&model, &mut d, &short)),
        "wrong size for q: expected nq = 7, got 6"
    );
    assert_eq!(
        msg(alg::crba(&model, &mut d, &short)),
        "wrong size for q: expected nq = 7, got 6"
    );
    assert_eq!(
        msg(alg::coriolis_matrix(&model, &mut d, &ok, &short)),
        expect_v
    );
    assert_eq!(
        msg(alg::aba(&model, &mut d, &ok, &ok, &short)),
        "wrong size for tau: expected nv = 7, got 6"
    );
    assert_eq!(
        msg(alg::kinetic_energy(&model, &mut d, &ok, &short)),
        expect_v
    );
    assert_eq!(
        msg(alg::potential_energy(&model, &mut d, &short)),
        "wrong size for q: expected nq = 7, got 6"
    );
    assert_eq!(
        msg(alg::gravity_derivative(&model, &mut d, &short)),
        "wrong size for q: expected nq = 7, got 6"
    );
    assert_eq!(
        msg(alg::frame_jacobian(
            &model,
            &mut d,
            &short,
            f,
            ReferenceFrame::WorldAligned
        )),
        "wrong size for q: expected nq = 7, got 6"
    );
    assert_eq!(
        msg(alg::frame_jacobian_time_variation(
            &model,
            &mut d,
            &ok,
            &short,
            f,
            ReferenceFrame::Local
        )),
        expect_v
    );
    let mut jac = OMatrix::<f64, U6, Dyn>::zeros(5);
    assert_eq!(
        msg(alg::frame_jacobian_into(
            &model,
            &d,
            f,
            ReferenceFrame::WorldAligned,
            &mut jac
        )),
        "wrong size for jacobian columns: expected nv = 7, got 5"
    );
    let flex = FlexibleJointModel::try_new(
        model.clone(),
        DVector::from_element(7, 1e4),
        DVector::from_element(7, 0.3),
    )
    .unwrap();
    let mut q_bar = DVector::zeros(7);
    assert_eq!(
        msg(flex.static_equivalent(&mut d, &short, &mut q_bar, FixedPointOptions::default())),
        "wrong size for theta: expected nq = 7, got 6"
    );
    let mut small = DMatrix::zeros(6, 6);
    assert_eq!(
        msg(flex.static_equivalent_jacobian_into(&mut d, &ok, &mut small)),
        "wrong size for out rows: expected nv = 7, got 6"
    );
    let mut out = DVector::zeros(6);
    assert_eq!(
        msg(flex.zeta_into(&mut d, &ok, &mut out)),
        "wrong size for out: expected nv = 7, got 6"
    );
}

#[test]
fn unknown_frame_lists_valid_frames_and_foreign_ids_are_refused() {
    let model = lwr3();
    let err = model.frame_id("tool").unwrap_err();
    let DynamicsError::UnknownFrame {
        ref name,
        ref valid,
    } = err
    else {
        panic!("{err:?}")
    };
    assert_eq!(name, "tool");
    assert_eq!(valid.len(), model.frames().len());
    let text = err.to_string();
    assert!(
        text.starts_with(
            "unknown frame `tool`; valid frames: lwr3_link_0, lwr3_joint_1, lwr3_link_1"
        ),
        "{text}"
    );
    assert!(text.contains("lwr3_ee"));
    // A frame id of a model with more frames.
    let tiny = ModelBuilder::new("tiny")
        .link("a", Inertia::zero())
        .link(
            "b",
            Inertia::new(1.0, Vector3::zeros(), Matrix3::identity()),
        )
        .revolute("j", "a", "b", Se3::identity(), Vector3::z())
        .build::<Dyn>()
        .unwrap();
    let mut d = RobotData::new(&tiny);
    let foreign = model.frame_id("lwr3_ee").unwrap();
    let q = DVector::zeros(1);
    assert_eq!(
        msg(alg::frame_jacobian(
            &tiny,
            &mut d,
            &q,
            foreign,
            ReferenceFrame::WorldAligned
        )),
        format!(
            "invalid frame id {}: the model has 3 frames",
            foreign.index()
        )
    );
}

fn unit() -> Inertia {
    Inertia::new(1.0, Vector3::new(0.0, 0.0, 0.1), Matrix3::identity() * 0.01)
}

#[test]
fn builder_refuses_bad_descriptions_naming_the_element() {
    let base = || {
        ModelBuilder::new("r")
            .link("a", Inertia::zero())
            .link("b", unit())
    };
    let id = Se3::identity();
    let e = msg(base().link("a", unit()).build::<Dyn>());
    assert_eq!(e, "duplicate link name `a`");
    let e = msg(base()
        .revolute("j", "a", "b", id, Vector3::z())
        .fixed("j", "b", "a", id)
        .build::<Dyn>());
    assert_eq!(e, "duplicate joint name `j`");
    let e = msg(base()
        .revolute("j", "a", "c", id, Vector3::z())
        .build::<Dyn>());
    assert_eq!(e, "<joint name=\"j\"> refers to unknown child link `c`");
    let e = msg(base()
        .revolute("j", "x", "b", id, Vector3::z())
        .build::<Dyn>());
    assert_eq!(e, "<joint name=\"j\"> refers to unknown parent link `x`");
    let e = msg(base()
        .link("c", unit())
        .revolute("j1", "a", "b", id, Vector3::z())
        .revolute("j2", "c", "b", id, Vector3::z())
        .build::<Dyn>());
    assert_eq!(
        e,
        "<link name=\"b\"> is the child of two joints: `j1` and `j2`"
    );
    let e = msg(base().build::<Dyn>());
    assert_eq!(
        e,
        "the robot is not a kinematic tree: several root links: a, b"
    );
    let e = msg(base()
        .link("c", unit())
        .revolute("j1", "b", "c", id, Vector3::z())
        .revolute("j2", "c", "b", id, Vector3::z())
        .build::<Dyn>());
    assert_eq!(
        e,
        "the robot is not a kinematic tree: link `b` is not connected to the root `a`"
    );
    let e = msg(base()
        .revolute("j", "a", "b", id, Vector3::zeros())
        .build::<Dyn>());
    assert_eq!(
        e,
        "<joint name=\"j\"> has an invalid axis [0.0, 0.0, 0.0]: it must be finite and non-zero"
    );
    let e = msg(ModelBuilder::new("r")
        .link("a", Inertia::zero())
        .link(
            "b",
            Inertia::new(-1.0, Vector3::zeros(), Matrix3::identity()),
        )
        .revolute("j", "a", "b", id, Vector3::z())
        .build::<Dyn>());
    assert_eq!(
        e,
        "<link name=\"b\"> has invalid inertial parameters: mass -1 must be finite and non-negative"
    );
    let e = msg(base()
        .revolute("j", "a", "b", id, Vector3::z())
        .build::<Const<2>>());
    assert_eq!(
        e,
        "model dimension mismatch: the type has 2 degrees of freedom, the robot has 1"
    );
    assert!(
        base()
            .revolute("j", "a", "b", id, Vector3::z())
            .build::<Const<1>>()
            .is_ok()
    );
}

const ARM: &str = r#"<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="base"/><child link="l1"/></joint>
  <joint name="slide" type="prismatic"><parent link="l1"/><child link="l2"/><axis xyz="0 0 2"/>
    <limit lower="0" upper="0.5" effort="10" velocity="1"/></joint>
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="spin"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="m1"><mechanicalReduction>1</mechanicalReduction></actuator></transmission>
  <ros2_control name="hw" type="system"><hardware><plugin>mock</plugin></hardware>
    <joint name="spin"><command_interface name="effort"/><state_interface name="position"/></joint>
    <joint name="slide"><command_interface name="effort"/></joint></ros2_control>
  <gazebo reference="l1"><material>Gazebo/Grey</material></gazebo>
</robot>"#;

#[test]
fn urdf_with_ros2_control_and_transmission_blocks_parses() {
    let model = urdf::parse_str::<Dyn>(ARM, "arm").unwrap();
    assert_eq!(model.nv(), 2);
    let names: Vec<&str> = model.joint_names().collect();
    assert_eq!(names, ["spin", "slide"]);
    let spin = &model.bodies()[0].joint;
    assert_eq!(spin.kind, JointKind::Revolute);
    assert_eq!(spin.axis, Vector3::x(), "URDF default axis is (1, 0, 0)");
    assert!(
        spin.lower.is_infinite() && spin.upper.is_infinite(),
        "continuous joints have no limits"
    );
    let slide = &model.bodies()[1].joint;
    assert_eq!(slide.kind, JointKind::Prismatic);
    assert_eq!(slide.axis, Vector3::z(), "axes are normalised");
    assert_eq!((slide.lower, slide.upper), (0.0, 0.5));
    // The rotated inertial frame is rotated into the link frame (trace is invariant).
    let i = model.bodies()[0].inertia;
    assert!((i.inertia_com.trace() - 0.03).abs() < 1e-15);
    assert_eq!(i.com, Vector3::new(0.0, 0.0, 0.1));
}

#[test]
fn unsupported_and_malformed_urdf_name_the_element() {
    let floating = ARM.replace("type=\"continuous\"", "type=\"floating\"");
    assert_eq!(
        msg(urdf::parse_str::<Dyn>(&floating, "f")),
        "unsupported joint type `floating` of <joint name=\"spin\"> (supported: revolute, continuous, prismatic, fixed)"
    );
    let planar = ARM.replace("type=\"prismatic\"", "type=\"planar\"");
    assert!(
        msg(urdf::parse_str::<Dyn>(&planar, "p")).contains("`planar` of <joint name=\"slide\">")
    );
    let no_child = ARM.replace("<child link=\"l2\"/>", "");
    let e = msg(urdf::parse_str::<Dyn>(&no_child, "arm.urdf"));
    assert!(
        e.starts_with(
            "cannot read URDF arm.urdf: line 9: <joint name=\"slide\"> has no <child link=...>"
        ),
        "{e}"
    );
    let broken = ARM.replace("</link>\n  <link name=\"l2\">", "\n  <link name=\"l2\">");
    let e = msg(urdf::parse_str::<Dyn>(&broken, "arm.urdf"));
    assert!(
        e.contains("not properly nested") || e.contains("never closed"),
        "{e}"
    );
    let e = msg(urdf::load_file::<Dyn>("/no/such/file.urdf"));
    assert!(e.starts_with("cannot read URDF /no/such/file.urdf:"), "{e}");
}

/// A description parsed once builds the model `parse_str` gives, in each dimension; the
/// text's errors come at the parse, the dimension's at the build.
#[test]
fn a_description_parsed_once_builds_the_parsed_model() {
    let description = urdf::parse_builder(ARM, "arm").unwrap();
    let dynamic = description.clone().build::<Dyn>().unwrap();
    let fixed = description.clone().build::<nalgebra::Const<2>>().unwrap();
    let want_dyn = urdf::parse_str::<Dyn>(ARM, "arm").unwrap();
    let want_fixed = urdf::parse_str::<nalgebra::Const<2>>(ARM, "arm").unwrap();
    assert_eq!(format!("{dynamic:?}"), format!("{want_dyn:?}"));
    assert_eq!(format!("{fixed:?}"), format!("{want_fixed:?}"));
    let e = msg(description.build::<nalgebra::Const<3>>());
    assert_eq!(e, msg(urdf::parse_str::<nalgebra::Const<3>>(ARM, "arm")));
    let floating = ARM.replace("type=\"continuous\"", "type=\"floating\"");
    assert_eq!(
        msg(urdf::parse_builder(&floating, "f")),
        msg(urdf::parse_str::<Dyn>(&floating, "f"))
    );
}
