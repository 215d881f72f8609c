//! A leg as a serial chain in Khalil's modified Denavit-Hartenberg (MDH)
//! notation: frame j follows frame j-1 by
//! `Rot(x, alpha_j) Trans(x, d_j) Rot(z, theta_j) Trans(z, r_j)`,
//! with `theta_j` the variable of a revolute joint and `r_j` that of a
//! prismatic one (Khalil & Dombre, Modeling, Identification and Control of
//! Robots, 2002, ch. 3); the constant `Rot(x, alpha_j) Trans(x, d_j)` may
//! be any rigid transform where a joint's axis is not in MDH form (see
//! [`Joint`]). Every leg kind is three such joints from the base to
//! the S-joint centre, which is free (it transmits no moment).

use crate::math::{Mat3, Real, Vec3};

/// Joint type: Khalil's sigma (0 revolute, 1 prismatic).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointType {
    /// Rotation about the joint's z axis; variable theta.
    Revolute,
    /// Translation along the joint's z axis; variable r.
    Prismatic,
}

/// One joint's constant part (the joint's own variable is left out): the
/// frame `F_j` it starts from, then `Rot(z, theta_j) Trans(z, r_j)`. In
/// Khalil's MDH, `F_j` is `Rot(x, alpha_j) Trans(x, d_j)`; a joint whose
/// axis is tilted out of the MDH form (a 6-RUS U-joint's first axis fixed
/// at any angle in the crank) gives `F_j` as a general rigid transform,
/// because the MDH form would place it by the common normal of two nearly
/// parallel axes, whose feet run off to infinity as the tilt vanishes.
#[derive(Clone, Copy, Debug)]
pub struct Joint {
    /// Revolute or prismatic.
    pub kind: JointType,
    /// Axes of `F_j` in frame j-1: `Rot(x, alpha_j)` in MDH; its third
    /// column is the joint axis `z_j`.
    pub fixed_rotation: Mat3,
    /// Origin of `F_j` in frame j-1: `(d_j, 0, 0)` in MDH, m.
    pub fixed_offset: Vec3,
    /// `cos(theta_j)`, `sin(theta_j)` for a prismatic joint (constant there).
    pub cos_theta: Real,
    /// See `cos_theta`.
    pub sin_theta: Real,
    /// `r_j` for a revolute joint (constant there), m.
    pub r: Real,
}

/// `Rot(x, alpha)` from `cos(alpha)`, `sin(alpha)`.
fn rot_x(cos_alpha: Real, sin_alpha: Real) -> Mat3 {
    Mat3::new(
        1.0, 0.0, 0.0, 0.0, cos_alpha, -sin_alpha, 0.0, sin_alpha, cos_alpha,
    )
}

impl Joint {
    /// A revolute joint with `theta` variable.
    pub fn revolute(alpha: Real, d: Real, r: Real) -> Self {
        let (sin_alpha, cos_alpha) = alpha.sin_cos();
        Self::revolute_cs(cos_alpha, sin_alpha, d, r)
    }

    /// A revolute joint whose twist is given by its cosine and sine.
    pub fn revolute_cs(cos_alpha: Real, sin_alpha: Real, d: Real, r: Real) -> Self {
        Self::revolute_from(rot_x(cos_alpha, sin_alpha), Vec3::new(d, 0.0, 0.0), r)
    }

    /// A revolute joint starting from the frame `(rotation, offset)` of
    /// frame j-1 (its axis is `rotation`'s third column), `r` along it.
    pub fn revolute_from(rotation: Mat3, offset: Vec3, r: Real) -> Self {
        Self {
            kind: JointType::Revolute,
            fixed_rotation: rotation,
            fixed_offset: offset,
            cos_theta: 1.0,
            sin_theta: 0.0,
            r,
        }
    }

    /// A prismatic joint with `r` variable.
    pub fn prismatic(alpha: Real, d: Real, theta: Real) -> Self {
        let (sin_alpha, cos_alpha) = alpha.sin_cos();
        let (sin_theta, cos_theta) = theta.sin_cos();
        Self {
            kind: JointType::Prismatic,
            fixed_rotation: rot_x(cos_alpha, sin_alpha),
            fixed_offset: Vec3::new(d, 0.0, 0.0),
            cos_theta,
            sin_theta,
            r: 0.0,
        }
    }
}

/// Inertial parameters of one link in its own MDH frame (Khalil's standard
/// parameters): mass, first moments `MS_j = m_j * c_j` and the inertia
/// `J_j` about the frame's origin.
#[derive(Clone, Copy, Debug)]
pub struct LinkInertia {
    /// `M_j`, kg.
    pub mass: Real,
    /// `MS_j`, kg m, frame j.
    pub first_moment: Vec3,
    /// `J_j`, kg m^2, about O_j, frame j axes.
    pub inertia: Mat3,
}

impl LinkInertia {
    /// A massless link (the U-joint cross).
    pub fn massless() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vec3::zeros(),
            inertia: Mat3::zeros(),
        }
    }

    /// A body of mass `mass` with centre of mass `com` and inertia
    /// `inertia_com` about it, both given in a frame rotated by `rotation`
    /// from the link frame (columns: that frame's axes in link axes).
    /// Moves the inertia to the link origin by the parallel-axis theorem.
    pub fn from_body(mass: Real, com_link: Vec3, rotation: &Mat3, inertia_com: &Mat3) -> Self {
        let inertia_link = rotation * inertia_com * rotation.transpose();
        let c = com_link;
        let parallel = (Mat3::identity() * c.norm_squared() - c * c.transpose()) * mass;
        Self {
            mass,
            first_moment: c * mass,
            inertia: inertia_link + parallel,
        }
    }
}

/// A leg's chain: where it starts, its joints, its links and its end point.
#[derive(Clone, Debug)]
pub struct Chain {
    /// Origin of frame 0 in the base frame (the leg's base joint centre), m.
    pub origin: Vec3,
    /// Orientation of frame 0 in the base frame (columns: frame 0 axes).
    pub rotation: Mat3,
    /// The three joints, base first.
    pub joints: [Joint; 3],
    /// Link j's inertial parameters in frame j.
    pub links: [LinkInertia; 3],
    /// The S-joint centre in frame 3, m.
    pub end: Vec3,
    /// Index (0-based) of the actuated joint in `joints`.
    pub actuated: usize,
}
