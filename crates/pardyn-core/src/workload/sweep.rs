//! Workspace sweeps: a grid of platform poses, each evaluated under a
//! set of load cases.

use crate::math::Real;
use crate::model::reader::TableReader;
use crate::model::{Dof, ModelError, DOF_TOLERANCE};
use crate::state::State;

/// One pose coordinate of a grid: `steps` values evenly spaced on
/// `[lo, hi]` (a single value when `steps` is 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// First value.
    pub lo: Real,
    /// Last value.
    pub hi: Real,
    /// Number of values.
    pub steps: usize,
}

impl Axis {
    /// Value `k` of `0..steps`.
    pub fn value(&self, k: usize) -> Real {
        if self.steps == 1 {
            self.lo
        } else {
            self.lo + (self.hi - self.lo) * k as Real / (self.steps - 1) as Real
        }
    }
}

/// Walks a sweep's grid in pose order, as an odometer, recomputing only
/// the axes whose step changed (the values are those of
/// [`WorkspaceSweep::pose`]).
#[derive(Clone, Debug)]
pub struct GridCursor<'a> {
    sweep: &'a WorkspaceSweep,
    digits: [usize; 6],
    pose: [Real; 6],
}

impl GridCursor<'_> {
    /// `x y z roll pitch yaw` of the current pose.
    // Called per sample from the engine, in another crate.
    #[inline]
    pub fn pose(&self) -> &[Real; 6] {
        &self.pose
    }

    /// The current pose at rest, as the 18 state columns.
    #[inline]
    pub fn state_columns(&self) -> [Real; 18] {
        let mut x = [0.0; 18];
        x[..6].copy_from_slice(&self.pose);
        x
    }

    /// Moves to the next pose.
    #[inline]
    pub fn advance(&mut self) {
        let axes = &self.sweep.axes;
        for k in (0..6).rev() {
            // An axis of one value never turns (most sweeps vary two or
            // three of the six): its digit stays 0, its value `lo`.
            if axes[k].steps == 1 {
                continue;
            }
            self.digits[k] += 1;
            if self.digits[k] < axes[k].steps {
                self.pose[k] = axes[k].value(self.digits[k]);
                return;
            }
            self.digits[k] = 0;
            self.pose[k] = axes[k].value(0);
        }
    }
}

/// How a load case loads the platform at each grid pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoadKind {
    /// At rest: gravity, payload and external wrench only.
    Static,
    /// A given twist `[v; w]` and acceleration `[a; dw]` (base frame).
    Motion {
        /// `vx vy vz wx wy wz`.
        twist: [Real; 6],
        /// `ax ay az dwx dwy dwz`.
        acceleration: [Real; 6],
    },
    /// Every translational acceleration up to `linear` (m/s^2) in any
    /// direction together with every angular acceleration up to `angular`
    /// (rad/s^2) in any direction, at the given twist: the drives must hold
    /// all of them. Evaluated exactly, not by sampling directions.
    WorstAcceleration {
        /// `vx vy vz wx wy wz`.
        twist: [Real; 6],
        /// Largest translational acceleration, m/s^2.
        linear: Real,
        /// Largest angular acceleration, rad/s^2.
        angular: Real,
    },
    /// A given twist and acceleration, like `Motion`, and at that state the
    /// capacities (payload mass, acceleration scale, worst-direction
    /// accelerations; see `dynamics::capacity`), written to
    /// `capacity.parquet`.
    Capacity {
        /// `vx vy vz wx wy wz`.
        twist: [Real; 6],
        /// `ax ay az dwx dwy dwz`: the direction the acceleration scale follows.
        acceleration: [Real; 6],
    },
}

/// A named load case.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadCase {
    /// Name (letters, digits, `_`): a column-name prefix in `workspace.parquet`.
    pub name: String,
    /// What it is.
    pub kind: LoadKind,
}

/// A grid of poses and the load cases evaluated at each.
#[derive(Clone, Debug, PartialEq)]
pub struct WorkspaceSweep {
    /// Name of the sweep.
    pub name: String,
    /// `x y z roll pitch yaw` axes; `x` varies slowest, `yaw` fastest.
    pub axes: [Axis; 6],
    /// Load cases (at least one).
    pub loads: Vec<LoadCase>,
}

/// Most poses in one sweep.
pub const MAX_POSES: u64 = 1_000_000_000_000_000;

const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

impl WorkspaceSweep {
    /// Number of grid poses.
    pub fn poses(&self) -> u64 {
        self.axes.iter().map(|a| a.steps as u64).product()
    }

    /// Pose `index` of the grid, at rest.
    pub fn pose(&self, index: u64) -> State {
        self.pose_at(&self.grid_index(index))
    }

    /// The per-axis step numbers of pose `index` (`yaw` fastest).
    pub fn grid_index(&self, index: u64) -> [usize; 6] {
        let mut rest = index;
        let mut digits = [0; 6];
        for k in (0..6).rev() {
            let steps = self.axes[k].steps as u64;
            digits[k] = (rest % steps) as usize;
            rest /= steps;
        }
        digits
    }

    /// Poses `start..start + n` into `columns` (`x` .. `yaw`, the first
    /// `n` entries of each): the values a cursor walks, a column at a time.
    /// Axis `k` keeps its value over runs of `stride` poses (the product of
    /// the faster axes' steps), so a column is a few fills and only the
    /// fastest varying axis computes a value per pose.
    pub fn fill_poses(&self, start: u64, n: usize, columns: [&mut [Real]; 6]) {
        let mut stride = 1u64;
        for (k, column) in columns.into_iter().enumerate().rev() {
            let axis = &self.axes[k];
            let steps = axis.steps as u64;
            let column = &mut column[..n];
            if steps == 1 {
                column.fill(axis.value(0));
                continue;
            }
            let mut digit = (start / stride) % steps;
            if stride == 1 {
                // The fastest varying axis: a value per pose.
                for x in column.iter_mut() {
                    *x = axis.value(digit as usize);
                    digit = if digit + 1 == steps { 0 } else { digit + 1 };
                }
                stride = steps;
                continue;
            }
            let mut left = stride - start % stride;
            let mut row = 0;
            while row < n {
                let run = (left as usize).min(n - row);
                column[row..row + run].fill(axis.value(digit as usize));
                row += run;
                left = stride;
                digit = if digit + 1 == steps { 0 } else { digit + 1 };
            }
            stride *= steps;
        }
    }

    /// A cursor at grid pose `index`, to walk the grid in order.
    pub fn cursor(&self, index: u64) -> GridCursor<'_> {
        let digits = self.grid_index(index);
        let pose = std::array::from_fn(|k| self.axes[k].value(digits[k]));
        GridCursor {
            sweep: self,
            digits,
            pose,
        }
    }

    /// The pose at per-axis step numbers `digits`, at rest.
    fn pose_at(&self, digits: &[usize; 6]) -> State {
        let mut s = [0.0; 18];
        for k in 0..6 {
            s[k] = self.axes[k].value(digits[k]);
        }
        State::from_array(&s)
    }

    /// Reads one `[[workspaces]]` table; axes not given take `home`'s
    /// value. A robot with fewer than six degrees of freedom sweeps only
    /// its free coordinates.
    pub(crate) fn from_table(
        mut t: TableReader<'_>,
        home: Option<[Real; 6]>,
        dof: &Dof,
    ) -> Result<Self, ModelError> {
        let name = t.string("name")?.to_string();
        let home = home.unwrap_or_default();
        let mut axes = [Axis {
            lo: 0.0,
            hi: 0.0,
            steps: 1,
        }; 6];
        for (k, key) in AXES.iter().enumerate() {
            axes[k] = axis(&mut t, key, home[k])?;
            let a = &axes[k];
            if !dof.is_free(k) && (a.steps > 1 || (a.lo - home[k]).abs() > DOF_TOLERANCE) {
                return Err(t.error(
                    key,
                    format!(
                        "`{key}` is not one of the robot's degrees of freedom ({}); it stays \
                         at its home value {}: leave it out",
                        dof.names().join(", "),
                        home[k]
                    ),
                ));
            }
        }
        // Products of steps could wrap around silently; no run ever gets
        // near this many (30 years at a million poses per second).
        let poses = axes
            .iter()
            .try_fold(1u64, |n, a| n.checked_mul(a.steps as u64))
            .filter(|&n| n <= MAX_POSES);
        if poses.is_none() {
            return Err(t.error(
                "x",
                format!("the grid x y z roll pitch yaw has more than {MAX_POSES:e} poses"),
            ));
        }
        let mut loads = Vec::new();
        for mut l in t.tables("loads")? {
            let name = l.string("name")?.to_string();
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(l.error(
                    "name",
                    format!("`{name}` must be letters, digits and _ (it prefixes column names)"),
                ));
            }
            if loads.iter().any(|x: &LoadCase| x.name == name) {
                return Err(l.error("name", format!("the load case `{name}` is defined twice")));
            }
            let kind = match l.string("kind")? {
                "static" => LoadKind::Static,
                "motion" => LoadKind::Motion {
                    twist: l.optional_numbers::<6>("twist")?.unwrap_or_default(),
                    acceleration: l.optional_numbers::<6>("acceleration")?.unwrap_or_default(),
                },
                "capacity" => LoadKind::Capacity {
                    twist: l.optional_numbers::<6>("twist")?.unwrap_or_default(),
                    acceleration: l.optional_numbers::<6>("acceleration")?.unwrap_or_default(),
                },
                "worst_acceleration" => {
                    let twist = l.optional_numbers::<6>("twist")?.unwrap_or_default();
                    let linear = l.non_negative_or_zero("linear")?;
                    let angular = l.non_negative_or_zero("angular")?;
                    LoadKind::WorstAcceleration {
                        twist,
                        linear,
                        angular,
                    }
                }
                other => {
                    return Err(l.error(
                        "kind",
                        format!(
                            "unknown load kind `{other}` (known: \"static\", \"motion\", \"worst_acceleration\", \"capacity\")"
                        ),
                    ))
                }
            };
            l.finish()?;
            loads.push(LoadCase { name, kind });
        }
        if loads.is_empty() {
            return Err(t.error(
                "loads",
                "a sweep needs at least one [[workspaces.loads]] table",
            ));
        }
        t.finish()?;
        Ok(Self { name, axes, loads })
    }
}

/// `key = value` (fixed) or `key = [lo, hi, steps]`; absent: `default`.
fn axis(t: &mut TableReader<'_>, key: &'static str, default: Real) -> Result<Axis, ModelError> {
    if let Some(v) = t.optional_number_or_array::<3>(key)? {
        return match v {
            Ok(x) => Ok(Axis {
                lo: x,
                hi: x,
                steps: 1,
            }),
            Err([lo, hi, steps]) => {
                if steps < 1.0 || steps.fract() != 0.0 || steps > 1e12 {
                    return Err(t.error(
                        key,
                        format!(
                            "[min, max, steps]: steps must be a positive integer, found {steps}"
                        ),
                    ));
                }
                if lo > hi {
                    return Err(t.error(
                        key,
                        format!("[min, max, steps]: min {lo} is above max {hi}"),
                    ));
                }
                Ok(Axis {
                    lo,
                    hi,
                    steps: steps as usize,
                })
            }
        };
    }
    Ok(Axis {
        lo: default,
        hi: default,
        steps: 1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sweep over axes `(lo, hi, steps)`, x to yaw.
    fn grid(axes: [(Real, Real, usize); 6]) -> WorkspaceSweep {
        WorkspaceSweep {
            name: "g".into(),
            axes: axes.map(|(lo, hi, steps)| Axis { lo, hi, steps }),
            loads: vec![],
        }
    }

    #[test]
    fn walking_the_grid_visits_the_poses_that_indexing_gives() {
        let sweep = grid([
            (-1.0, 1.0, 3),
            (0.0, 0.0, 1),
            (0.5, 0.7, 2),
            (0.0, 0.0, 1),
            (-0.1, 0.1, 5),
            (0.3, 0.3, 1),
        ]);
        assert_eq!(sweep.poses(), 30);
        let mut cursor = sweep.cursor(7);
        for index in 7..30 {
            let x = cursor.state_columns();
            assert_eq!(State::from_array(&x), sweep.pose(index), "pose {index}");
            cursor.advance();
        }
        let last = sweep.pose(29);
        assert_eq!(last.position.x, 1.0);
        assert_eq!(last.orientation.y, 0.1);
        assert_eq!(sweep.pose(0).position.z, 0.5);
    }

    #[test]
    fn filling_columns_gives_the_poses_a_cursor_walks() {
        let sweep = grid([
            (-1.0, 1.0, 3),
            (0.0, 0.0, 1),
            (0.5, 0.7, 4),
            (0.2, 0.2, 1),
            (-0.1, 0.1, 5),
            (-0.3, 0.3, 7),
        ]);
        // And with the fastest axes fixed (one step), as a planar sweep has.
        let mut planar = sweep.clone();
        planar.axes[4].steps = 1;
        planar.axes[5].steps = 1;
        for sweep in [&sweep, &planar] {
            let poses = sweep.poses() as usize;
            let cases = [
                (0, poses),
                (1, poses / 2),
                (poses / 3, poses / 3 + 1),
                (poses - 1, 1),
            ];
            for (start, n) in cases {
                let mut columns = vec![vec![Real::NAN; n + 2]; 6];
                let [a, b, c, d, e, f] = &mut columns[..] else {
                    unreachable!("six columns")
                };
                sweep.fill_poses(start as u64, n, [a, b, c, d, e, f]);
                let mut cursor = sweep.cursor(start as u64);
                for row in 0..n {
                    for (k, column) in columns.iter().enumerate() {
                        assert_eq!(
                            column[row].to_bits(),
                            cursor.pose()[k].to_bits(),
                            "pose {} axis {k}",
                            start + row
                        );
                    }
                    cursor.advance();
                }
                assert!(columns.iter().all(|c| c[n].is_nan()), "past the poses");
            }
        }
    }
}
