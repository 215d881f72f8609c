//! A robot as a MuJoCo model (MJCF XML): every leg a chain of bodies with
//! the hinge and slide joints of its MDH chain, placed at a pose (the
//! robot's `home`) so that MuJoCo's `qpos0` is that pose; the platform a
//! free body; each loop closed by a `connect` equality at the leg's
//! joint centre on the platform, and where that joint is a U-joint, by a
//! cross body turning on the rod and a second `connect` on the cross's
//! platform-side axis; a `motor` on every actuated joint. `docs/mjcf.md`
//! says what is exported, what is not, and why the solver settings are
//! these.

use std::fmt::Write;

use nalgebra::{Rotation3, UnitQuaternion};

use crate::kinematics::{cross_axis, inverse_geometry, robot_geometry};
use crate::math::{Mat3, Real, Vec3};
use crate::model::{JointType, Leg, LinkInertia, PlatformJoint, Robot};
use crate::state::{State, Status};

/// Integration step written into `<option timestep>`, s. MuJoCo's
/// departure from the rigid model is second order in it (the loop
/// closures' time constant is four steps); at this step the shipped robots
/// follow pardyn's forces open loop within 2.5e-6 m over a second
/// (`docs/mjcf.md`).
pub const DEFAULT_TIMESTEP: Real = 2.5e-4;

/// Mass (kg) and principal moments (kg m^2) of a platform U-joint's cross,
/// massless in pardyn: MuJoCo needs a moving body to have both, and this
/// changes the static forces by about 1e-12 relative (docs/mjcf.md).
const CROSS_MASS: Real = 1e-12;

/// Why a robot cannot be written as MJCF.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MjcfError {
    /// The pose the model is built at is not a computable configuration:
    /// the legs cannot be placed there.
    #[error(
        "the robot cannot be placed at pose {pose:?}: {status} (the MJCF model is built at a pose \
         where every leg's inverse geometric model holds)"
    )]
    Pose {
        /// `[x, y, z, roll, pitch, yaw]`, m and rad.
        pose: [Real; 6],
        /// What the geometry reported there.
        status: Status,
    },
    /// The time step is not a positive finite number.
    #[error("the time step must be positive and finite, found {0} s")]
    Timestep(Real),
}

/// How the model is written.
#[derive(Clone, Copy, Debug)]
pub struct MjcfOptions {
    /// Platform pose `[x, y, z, roll, pitch, yaw]` at which bodies are
    /// placed (MuJoCo's `qpos0`).
    pub pose: [Real; 6],
    /// `<option timestep>`, s.
    pub timestep: Real,
}

/// The MJCF document of `robot` built at `options.pose`.
pub fn to_mjcf(robot: &Robot, options: &MjcfOptions) -> Result<String, MjcfError> {
    let pose = options.pose;
    if !(options.timestep.is_finite() && options.timestep > 0.0) {
        return Err(MjcfError::Timestep(options.timestep));
    }
    let state = State::at_rest(
        Vec3::new(pose[0], pose[1], pose[2]),
        Vec3::new(pose[3], pose[4], pose[5]),
    );
    // The whole robot's geometry must be `ok` at the pose (reachable, in
    // stroke, away from singularities): MuJoCo's initial state is this
    // configuration, and a singular one would start the simulation there.
    let geometry = robot_geometry(robot, &state)
        .geometry
        .map_err(|status| MjcfError::Pose { pose, status })?;
    let rotation = geometry.rotation;

    let mut x = String::new();
    let model_name = escape(&robot.name);
    // Writing to a String cannot fail; `write!` returns a Result only
    // because fmt::Write is generic, hence the `let _`.
    let _ = writeln!(x, "<mujoco model=\"{model_name}\">");
    let _ = writeln!(
        x,
        "  <!-- Written by pardyn {} export-mjcf from robot `{model_name}` at pose {}.\n       \
         Units SI; angles in radians. See docs/mjcf.md. -->",
        env!("CARGO_PKG_VERSION"),
        escape(&format!("{pose:?}")),
    );
    // Inertias come only from <inertial>: the model has no geometry that
    // could add mass. `boundinertia` lifts principal moments below 1e-12
    // kg m^2 (a translating slider's, which never acts) above MuJoCo's
    // minimum for moving bodies.
    x.push_str("  <compiler angle=\"radian\" inertiafromgeom=\"false\" boundinertia=\"1e-12\"/>\n");
    let _ = writeln!(
        x,
        "  <option timestep=\"{}\" gravity=\"{}\" integrator=\"RK4\" solver=\"Newton\" \
         jacobian=\"dense\" iterations=\"200\" tolerance=\"1e-12\" \
         ls_iterations=\"50\">",
        num(options.timestep),
        vec3(&robot.gravity)
    );
    x.push_str("    <flag contact=\"disable\"/>\n  </option>\n");
    // The loop closures, and the dry friction of the drives, as stiff as
    // MuJoCo allows at this step: impedance 0.9999 (the largest; the
    // constraint force is that of a hard constraint but for 1e-4 of it)
    // and a time constant of 4 steps, critically damped, for the drift
    // (MuJoCo needs at least 2 steps for stability). MuJoCo's defaults
    // (0.9 to 0.95, 0.02 s) would let the loops stretch visibly and turn
    // Coulomb friction into a soft viscous law near zero speed.
    let tight = format!(
        "solref=\"{} 1\" solimp=\"0.9999 0.9999 0.001 0.5 2\"",
        num(4.0 * options.timestep)
    );
    let friction = tight
        .replace("solref", "solreffriction")
        .replace("solimp", "solimpfriction");
    let _ = writeln!(
        x,
        "  <default>\n    <equality {tight}/>\n    <joint {friction}/>\n  </default>"
    );
    x.push_str("  <worldbody>\n");

    // Each platform U-joint's cross is a body on the rod turning about s2;
    // its platform-side hinge is closed by a second `connect` one platform
    // radius out along its axis: (leg, that point in the platform frame).
    let arm = robot.platform_radius;
    let mut crosses = Vec::new();
    for (i, leg) in robot.legs.iter().enumerate() {
        let b_o = state.position + rotation * leg.platform_point;
        let (_, joints) =
            inverse_geometry(leg, &b_o).map_err(|(status, _)| MjcfError::Pose { pose, status })?;
        let values: [Real; 3] = std::array::from_fn(|j| match leg.chain.joints[j].kind {
            JointType::Revolute => joints.sin_theta[j].atan2(joints.cos_theta[j]),
            JointType::Prismatic => joints.r[j],
        });
        let g = &geometry.legs[i];
        // Frame j's orientation in the base frame: frame 0 then the links'
        // relative rotations (LegGeometry keeps frame 3's only).
        let mut frames = [Mat3::identity(); 3];
        let mut r = leg.chain.rotation;
        for (j, frame) in frames.iter_mut().enumerate() {
            r *= g.rotation[j];
            *frame = r;
        }
        let cross = match leg.platform_joint {
            PlatformJoint::Spherical => None,
            PlatformJoint::Universal { axis } => {
                let s2 = frames[2].transpose() * cross_axis(leg, g);
                let a = frames[2].transpose() * (rotation * axis);
                crosses.push((i + 1, leg.platform_point + axis * arm));
                Some((s2, a * arm))
            }
        };
        write_leg(&mut x, i + 1, leg, &values, &frames, &g.o_origin, cross);
    }

    write_platform(&mut x, robot, &state.position, &rotation, &crosses);
    x.push_str("  </worldbody>\n  <equality>\n");
    for (i, leg) in robot.legs.iter().enumerate() {
        let n = i + 1;
        let _ = writeln!(
            x,
            "    <connect name=\"leg{n}_s\" body1=\"{}\" body2=\"platform\" anchor=\"{}\"/>",
            last_body_name(n),
            vec3(&leg.chain.end)
        );
    }
    for (n, point) in &crosses {
        let _ = writeln!(
            x,
            "    <connect name=\"leg{n}_u\" body1=\"platform\" body2=\"leg{n}_cross\" anchor=\"{}\"/>",
            vec3(point)
        );
    }
    x.push_str("  </equality>\n  <actuator>\n");
    for (i, leg) in robot.legs.iter().enumerate() {
        let n = i + 1;
        let _ = writeln!(
            x,
            "    <motor name=\"tau_{n}\" joint=\"leg{n}_q{}\" gear=\"1\"/>",
            leg.chain.actuated + 1
        );
    }
    x.push_str("  </actuator>\n</mujoco>\n");
    Ok(x)
}

/// The leg's last body, which carries its S-joint centre.
fn last_body_name(leg: usize) -> String {
    format!("leg{leg}_link3")
}

/// One leg as nested bodies. Link j of the MDH chain becomes body
/// `leg{n}_link{j}` in MDH frame j at the pose, moved by joint j. A
/// massless link (a U-joint's cross) makes no body: MuJoCo rejects moving
/// bodies without mass, and a body may carry several joints applied in
/// order, so its joint moves the next body instead, with its axis and
/// centre written in that body's frame. That is exact: rotating about
/// joint j and then joint j+1 is what the MDH chain does. `cross` is a
/// platform U-joint's: its leg-side axis `s2` in the last body's frame and
/// the point of its second `connect` in the cross's.
fn write_leg(
    x: &mut String,
    n: usize,
    leg: &Leg,
    values: &[Real; 3],
    frames: &[Mat3; 3],
    origins: &[Vec3; 3],
    cross: Option<(Vec3, Vec3)>,
) {
    let chain = &leg.chain;
    let mut parent_rotation = Mat3::identity();
    let mut parent_origin = Vec3::zeros();
    let mut pending: Vec<usize> = Vec::new();
    let mut depth = 0;
    for j in 0..3 {
        let link = &chain.links[j];
        pending.push(j);
        // The last link (the rod) always has mass: the file requires it.
        if link.mass <= 0.0 && j < 2 {
            continue;
        }
        let (rotation, origin) = (frames[j], origins[j]);
        let relative = parent_rotation.transpose() * rotation;
        let offset = parent_rotation.transpose() * (origin - parent_origin);
        let indent = "  ".repeat(depth + 2);
        let _ = writeln!(
            x,
            "{indent}<body name=\"leg{n}_link{}\" pos=\"{}\" quat=\"{}\">",
            j + 1,
            vec3(&offset),
            quat(&relative)
        );
        let (com, inertia) = about_centre_of_mass(link);
        let _ = writeln!(
            x,
            "{indent}  <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{}\"/>",
            vec3(&com),
            num(link.mass),
            full_inertia(&inertia)
        );
        for &k in &pending {
            write_joint(
                x, &indent, n, leg, k, values[k], &rotation, &origin, frames, origins,
            );
        }
        if j == 2 {
            let _ = writeln!(
                x,
                "{indent}  <site name=\"leg{n}_s\" pos=\"{}\" size=\"0.005\"/>",
                vec3(&chain.end)
            );
            if let Some((s2, site)) = cross {
                let _ = writeln!(
                    x,
                    "{indent}  <body name=\"leg{n}_cross\" pos=\"{}\">\n{indent}    \
                     <inertial pos=\"0 0 0\" mass=\"{m}\" diaginertia=\"{m} {m} {m}\"/>\n{indent}    \
                     <joint name=\"leg{n}_u\" type=\"hinge\" pos=\"0 0 0\" axis=\"{}\"/>\n{indent}    \
                     <site name=\"leg{n}_u\" pos=\"{}\" size=\"0.005\"/>\n{indent}  </body>",
                    vec3(&chain.end),
                    vec3(&s2),
                    vec3(&site),
                    m = num(CROSS_MASS),
                );
            }
        }
        pending.clear();
        parent_rotation = rotation;
        parent_origin = origin;
        depth += 1;
    }
    for d in (0..depth).rev() {
        let _ = writeln!(x, "{}</body>", "  ".repeat(d + 2));
    }
}

/// Joint k of leg `n` inside the body whose frame is (`rotation`,
/// `origin`): its axis z_k and centre O_k in that body's frame; `ref` is
/// its MDH variable at the pose, so MuJoCo's qpos equals pardyn's joint
/// variables (q_i for the actuated joint).
#[allow(clippy::too_many_arguments)]
fn write_joint(
    x: &mut String,
    indent: &str,
    n: usize,
    leg: &Leg,
    k: usize,
    value: Real,
    rotation: &Mat3,
    origin: &Vec3,
    frames: &[Mat3; 3],
    origins: &[Vec3; 3],
) {
    let axis = rotation.transpose() * frames[k].column(2);
    let centre = rotation.transpose() * (origins[k] - origin);
    let kind = match leg.chain.joints[k].kind {
        JointType::Revolute => "hinge",
        JointType::Prismatic => "slide",
    };
    let mut extra = String::new();
    if k == leg.chain.actuated {
        if let Some([lo, hi]) = leg.stroke {
            let _ = write!(extra, " limited=\"true\" range=\"{} {}\"", num(lo), num(hi));
        }
        if leg.viscous > 0.0 {
            let _ = write!(extra, " damping=\"{}\"", num(leg.viscous));
        }
        if leg.coulomb > 0.0 {
            let _ = write!(extra, " frictionloss=\"{}\"", num(leg.coulomb));
        }
    }
    let _ = writeln!(
        x,
        "{indent}  <joint name=\"leg{n}_q{}\" type=\"{kind}\" pos=\"{}\" axis=\"{}\" ref=\"{}\"{extra}/>",
        k + 1,
        vec3(&centre),
        vec3(&axis),
        num(value)
    );
}

/// The platform as a free body in the platform frame at the pose, with the
/// second-`connect` sites of its U-joints (`crosses`: leg, site in the platform
/// frame), and the payload, if any, as a body welded to it (no joint).
fn write_platform(
    x: &mut String,
    robot: &Robot,
    position: &Vec3,
    rotation: &Mat3,
    crosses: &[(usize, Vec3)],
) {
    let p = &robot.platform;
    let _ = writeln!(
        x,
        "    <body name=\"platform\" pos=\"{}\" quat=\"{}\">\n      <freejoint name=\"platform\"/>\n      \
         <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{}\"/>",
        vec3(position),
        quat(rotation),
        vec3(&p.com),
        num(p.mass),
        full_inertia(&p.inertia)
    );
    for (i, leg) in robot.legs.iter().enumerate() {
        let _ = writeln!(
            x,
            "      <site name=\"platform_s{}\" pos=\"{}\" size=\"0.005\"/>",
            i + 1,
            vec3(&leg.platform_point)
        );
    }
    for (n, site) in crosses {
        let _ = writeln!(
            x,
            "      <site name=\"platform_u{n}\" pos=\"{}\" size=\"0.005\"/>",
            vec3(site)
        );
    }
    if let Some(payload) = &robot.payload {
        let _ = writeln!(
            x,
            "      <body name=\"payload\">\n        <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{}\"/>\n      </body>",
            vec3(&payload.com),
            num(payload.mass),
            full_inertia(&payload.inertia)
        );
    }
    x.push_str("    </body>\n");
}

/// A link's centre of mass and inertia about it, link axes, from Khalil's
/// parameters about the link origin (the parallel-axis theorem undone).
fn about_centre_of_mass(link: &LinkInertia) -> (Vec3, Mat3) {
    let c = link.first_moment / link.mass;
    let parallel = (Mat3::identity() * c.norm_squared() - c * c.transpose()) * link.mass;
    (c, link.inertia - parallel)
}

/// MJCF's `fullinertia`: Ixx Iyy Izz Ixy Ixz Iyz.
fn full_inertia(i: &Mat3) -> String {
    // Symmetrised: the file's matrices are symmetric to 1e-9 relative and
    // the parallel-axis terms exactly, but MuJoCo reads only one triangle.
    let s = (i + i.transpose()) * 0.5;
    [
        s[(0, 0)],
        s[(1, 1)],
        s[(2, 2)],
        s[(0, 1)],
        s[(0, 2)],
        s[(1, 2)],
    ]
    .map(num)
    .join(" ")
}

/// MuJoCo's quaternion `w x y z` of a rotation matrix.
fn quat(r: &Mat3) -> String {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    [q.w, q.i, q.j, q.k].map(num).join(" ")
}

fn vec3(v: &Vec3) -> String {
    [v.x, v.y, v.z].map(num).join(" ")
}

/// Shortest text that reads back as the same f64 (exponent form for very
/// large or small magnitudes), which MuJoCo's parser accepts.
fn num(v: Real) -> String {
    format!("{v:?}")
}

/// Text made safe inside an XML attribute or comment.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // `--` may not appear inside a comment.
            '-' if out.ends_with('-') => out.push_str("&#45;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' && c != '\r' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}
