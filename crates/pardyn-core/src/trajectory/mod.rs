//! Trajectories: platform motions over time, sampled at a rate into
//! [`State`]s (pose, twist and acceleration in the base frame, as the
//! contract defines them: `v` the velocity of the platform origin, `w` the
//! angular velocity, `a = dv/dt`, `dw = dw/dt`).
//!
//! Each `[[trajectories]]` table of a workload file has `name` (string),
//! `kind` and `rate` (Hz, positive; optional for `file`), and the keys of its
//! kind; unknown keys are errors. Poses are `[x, y, z, roll, pitch, yaw]` with
//! `R = Rz(yaw) Ry(pitch) Rx(roll)`; "start" defaults to the robot's home.
//!
//! | kind | keys |
//! | --- | --- |
//! | `segments` | `start` (pose, optional), `start_velocity` (`[vx, vy, vz, wx, wy, wz]`, optional, default 0), `[[segments]]` each `duration` (s) and `acceleration` (`[ax, ay, az, dwx, dwy, dwz]`, base frame) |
//! | `quintic` | `start` (pose, optional), `duration` (s, optional default for every move), `[[moves]]` each `pose` and `duration` (optional if the trajectory's is given) |
//! | `circle` | `centre`, `radius`, `axis` (default `[0, 0, 1]`), `period` (s per turn) or `speed` (m/s along the path), `turns` (default 1), `rise` (m per turn, default 0), `orientation` (`[roll, pitch, yaw]`, default 0), `ramp` (s, default 0) |
//! | `sinusoid` | `centre` (pose, optional), `amplitude`, `frequency` (Hz, >= 0), `phase` (rad, default 0), each 6 numbers, `duration` (s) |
//! | `file` | `path` (relative to the workload file's folder), `rate` (only used, and then required, if the file has no `t` column) |
//!
//! Formulas (each kind's module has the details):
//!
//! - `segments`: on segment `i` from `t_i`, `tau = t - t_i`:
//!   `p = p_i + v_i tau + a_i tau^2 / 2`, `v = v_i + a_i tau`, `w = w_i + dw_i tau`
//!   (exact); the orientation solves `dR/dt = skew(w) R` by the sixth-order
//!   Magnus expansion on steps with `|w| delta <= 0.01`, `|dw| delta^2 <= 5e-4`
//!   (about 2e-16 rad per step; exact when `w` and `dw` are parallel).
//! - `quintic`: `q = (1 - s) P_i + s P_{i+1}`, `s = 10 tau^3 - 15 tau^4 + 6 tau^5`,
//!   `tau = (t - t_i) / T_i`, in each of the six pose coordinates.
//! - `circle`: `p = centre + radius (u cos theta + e sin theta) + rise theta / (2 pi) n`,
//!   `theta = Omega t`, or with a ramp `r` quartic blends
//!   `theta = Omega r (tau^3 - tau^4 / 2)`, `tau = t / r`, at both ends
//!   (duration `2 pi turns / Omega + r`).
//! - `sinusoid`: `q_k = centre_k + amplitude_k sin(2 pi frequency_k t + phase_k)`.
//! - `quintic` and `sinusoid` get `w`, `dw` from the angle rates by
//!   [`angular_motion`]: `w = r' e_r + p' e_p + y' z` and its exact derivative.
//!
//! The main API is [`Trajectory::sample`]: the `k`-th sample's time and
//! state, for `k < sample_count()`, the same for every kind.

mod angular;
mod circle;
mod file;
mod quintic;
mod segments;
mod sinusoid;

pub use angular::{angular_motion, rpy_from_rotation};

/// Most orientation integration steps the `segments` trajectories of one
/// workload take together.
pub const MAX_INTEGRATION_STEPS: usize = segments::MAX_STEPS;

use crate::files::DataDir;
use crate::math::{Real, Vec3};
use crate::model::reader::TableReader;
use crate::model::ModelError;
use crate::state::State;

use circle::Circle;
use file::FileStates;
use quintic::Quintic;
use segments::Segments;
use sinusoid::Sinusoid;

/// The default start pose handed to a kind's reader: the robot's home.
type Start = Option<[Real; 6]>;

/// A named platform motion and the rate it is sampled at.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// The `name` key.
    pub name: String,
    /// Sample rate, Hz. For a `file` trajectory: the `rate` key if given,
    /// else the mean rate of its `t` column, `(rows - 1) / (t_last - t_first)`
    /// (0 when that is not a positive finite number).
    pub rate: f64,
    motion: Motion,
}

#[derive(Clone, Debug)]
enum Motion {
    Segments(Segments),
    Quintic(Quintic),
    Circle(Circle),
    Sinusoid(Sinusoid),
    File(FileStates),
}

/// The kinds, as `kind` names them.
const KINDS: [&str; 5] = ["segments", "quintic", "circle", "sinusoid", "file"];

impl Trajectory {
    /// Reads one `[[trajectories]]` table of a workload file. `start` is the
    /// default start pose `[x, y, z, roll, pitch, yaw]` (the robot's home)
    /// used where the table gives none; `dir` resolves and reads a `file`
    /// trajectory's relative `path`. Every error names the field
    /// (`trajectories[1].segments[2].duration`); unknown keys are errors.
    pub(crate) fn from_table(
        mut t: TableReader<'_>,
        start: Option<[f64; 6]>,
        dir: &DataDir<'_>,
        steps_left: &mut usize,
    ) -> Result<Self, ModelError> {
        let name = t.string("name")?.to_string();
        if name.trim().is_empty() {
            return Err(t.error("name", "must not be empty"));
        }
        let kind = t.string("kind")?;
        if !KINDS.contains(&kind) {
            return Err(t.error(
                "kind",
                format!(
                    "unknown kind `{kind}`; expected one of {}",
                    KINDS.join(", ")
                ),
            ));
        }
        let (motion, rate) = if kind == "file" {
            let (states, rate) = FileStates::from_table(&mut t, dir)?;
            (Motion::File(states), rate)
        } else {
            let rate = t.positive("rate")?;
            let motion = match kind {
                "segments" => Motion::Segments(Segments::from_table(&mut t, start, steps_left)?),
                "quintic" => Motion::Quintic(Quintic::from_table(&mut t, start)?),
                "circle" => Motion::Circle(Circle::from_table(&mut t, start)?),
                _ => Motion::Sinusoid(Sinusoid::from_table(&mut t, start)?),
            };
            (motion, rate)
        };
        t.finish()?;
        Ok(Self { name, rate, motion })
    }

    /// The `kind` key: `"segments"`, `"quintic"`, `"circle"`, `"sinusoid"`
    /// or `"file"`.
    pub fn kind(&self) -> &'static str {
        match self.motion {
            Motion::Segments(_) => KINDS[0],
            Motion::Quintic(_) => KINDS[1],
            Motion::Circle(_) => KINDS[2],
            Motion::Sinusoid(_) => KINDS[3],
            Motion::File(_) => KINDS[4],
        }
    }

    /// Length of the motion, s: the sum of the segments' or moves'
    /// durations; `turns / turning rate + ramp` for a circle; the `duration`
    /// key for a sinusoid; for a file, `t_last - t_first` or, without a `t`
    /// column, `(rows - 1) / rate` (0 for an empty file).
    pub fn duration(&self) -> f64 {
        match &self.motion {
            Motion::Segments(m) => m.duration(),
            Motion::Quintic(m) => m.duration(),
            Motion::Circle(m) => m.duration(),
            Motion::Sinusoid(m) => m.duration(),
            Motion::File(f) => match (&f.time, f.states.len()) {
                (_, 0) => 0.0,
                (Some(time), n) => time[n - 1] - time[0],
                (None, n) => (n - 1) as f64 / self.rate,
            },
        }
    }

    /// Number of samples: `floor(duration * rate + 1e-9) + 1` (from `t = 0`
    /// to the duration inclusive, at `rate`); for a file, its rows.
    pub fn sample_count(&self) -> usize {
        match &self.motion {
            Motion::File(f) => f.states.len(),
            _ => (self.duration() * self.rate + 1e-9).floor() as usize + 1,
        }
    }

    /// Time of sample `k`, s: `k as f64 / rate`; for a file with a `t`
    /// column, its row `k`'s `t` (panics if `k >= sample_count()`).
    pub fn sample_time(&self, k: usize) -> f64 {
        match &self.motion {
            Motion::File(FileStates {
                time: Some(time), ..
            }) => time[k],
            _ => k as f64 / self.rate,
        }
    }

    /// Sample `k` (for `k < sample_count()`): its time
    /// ([`Trajectory::sample_time`]) and state: [`Trajectory::state_at`] that
    /// time, or, for a file, row `k` as given (panics if `k` is out of range;
    /// the analytic kinds continue their motion past the end).
    pub fn sample(&self, k: usize) -> (f64, State) {
        let t = self.sample_time(k);
        match &self.motion {
            Motion::File(f) => (t, f.states[k]),
            _ => (t, self.state_at(t)),
        }
    }

    /// Every sample, `(t, state)`, in order.
    pub fn samples(&self) -> impl ExactSizeIterator<Item = (f64, State)> + '_ {
        (0..self.sample_count()).map(|k| self.sample(k))
    }

    /// The state at time `t`, s, from the kind's formulas (analytic; no
    /// numerical differentiation). At a boundary between segments or moves
    /// (to within 1e-9 s, or 1e-9 relative past 1 s) the one starting there
    /// gives the acceleration, the last one at the end. Before 0 and after
    /// the duration: segments keep the first or last acceleration, quintic
    /// moves and ramped circles rest at their ends, unramped circles and
    /// sinusoids go on. A file trajectory holds each row until the next
    /// row's time (the first row before it; NaN everywhere if empty).
    pub fn state_at(&self, t: f64) -> State {
        match &self.motion {
            Motion::Segments(m) => m.state_at(t),
            Motion::Quintic(m) => m.state_at(t),
            Motion::Circle(m) => m.state_at(t),
            Motion::Sinusoid(m) => m.state_at(t),
            Motion::File(f) => {
                let n = f.states.len();
                if n == 0 {
                    return State::from_array(&[f64::NAN; 18]);
                }
                let k = match &f.time {
                    Some(time) => time.partition_point(|&x| x <= t),
                    // `as` saturates; so must the step past it (t = inf).
                    None if t >= 0.0 => ((t * self.rate + 1e-9).floor() as usize).saturating_add(1),
                    None => 0,
                };
                f.states[k.clamp(1, n) - 1]
            }
        }
    }
}

impl Trajectory {
    /// Times inside `(0, duration)` where the motion is not smooth: segment
    /// and move boundaries (the acceleration or the jerk jumps), the ends of
    /// a circle's ramps, a file's rows (held until the next). An integrator
    /// that steps across none of them keeps its order of accuracy.
    pub fn breakpoints(&self) -> Vec<f64> {
        let inside = |b: &f64| *b > 0.0 && *b < self.duration();
        let all = match &self.motion {
            Motion::Segments(m) => m.boundaries(),
            Motion::Quintic(m) => m.boundaries(),
            Motion::Circle(m) => m.ramp_ends(),
            Motion::Sinusoid(_) => Vec::new(),
            Motion::File(_) => (0..self.sample_count())
                .map(|k| self.sample_time(k))
                .collect(),
        };
        all.into_iter().filter(inside).collect()
    }

    /// The state at `t` as the piece ending there gives it: the left limit
    /// at a [`breakpoint`](Self::breakpoints), [`Trajectory::state_at`]
    /// elsewhere. (Where the motion is continuous the two agree.)
    pub fn state_before(&self, t: f64) -> State {
        match &self.motion {
            Motion::Segments(m) => m.state_before(t),
            Motion::File(f) => {
                let n = f.states.len();
                if n == 0 {
                    return State::from_array(&[f64::NAN; 18]);
                }
                let k = match &f.time {
                    Some(time) => time.partition_point(|&x| x < t),
                    None if t > 0.0 => (t * self.rate - 1e-9).ceil() as usize,
                    None => 0,
                };
                f.states[k.clamp(1, n) - 1]
            }
            _ => self.state_at(t),
        }
    }
}

/// True if `t` is at the boundary time `b`: within 1e-9 s, or 1e-9
/// relative past 1 s (sums of durations and `k / rate` may round apart).
fn near(t: Real, b: Real) -> bool {
    (t - b).abs() <= 1e-9 * b.abs().max(1.0)
}

/// Index of the piece (of those starting at `start(item)`, increasing) that
/// `t` falls in: the last starting at or before `t`, or [`near`] it; the
/// first for `t` before them all.
fn boundary_index<T>(items: &[T], start: impl Fn(&T) -> Real, t: Real) -> usize {
    items
        .partition_point(|s| start(s) <= t || near(t, start(s)))
        .saturating_sub(1)
}

/// A pose `key`, or `default` if absent; an error if both are missing.
fn required6(
    t: &mut TableReader<'_>,
    key: &'static str,
    default: Start,
) -> Result<[Real; 6], ModelError> {
    t.optional_numbers::<6>(key)?.or(default).ok_or_else(|| {
        t.error(
            key,
            "missing, and there is no home pose to default to; expected [x, y, z, roll, pitch, yaw]",
        )
    })
}

/// `([x0, x1, x2], [x3, x4, x5])` as two vectors.
fn vec3_pair(x: &[Real; 6]) -> (Vec3, Vec3) {
    (Vec3::new(x[0], x[1], x[2]), Vec3::new(x[3], x[4], x[5]))
}

/// The state of a pose `[x, y, z, roll, pitch, yaw]` given with its first
/// and second time derivatives: `w` and `dw` from the angle rates exactly.
fn state_from_pose_derivatives(q: &[Real; 6], dq: &[Real; 6], ddq: &[Real; 6]) -> State {
    let (p, rpy) = vec3_pair(q);
    let (v, rpy_dot) = vec3_pair(dq);
    let (acc, rpy_ddot) = vec3_pair(ddq);
    let (w, dw) = angular_motion(&rpy, &rpy_dot, &rpy_ddot);
    State {
        position: p,
        orientation: rpy,
        velocity: v,
        angular_velocity: w,
        acceleration: acc,
        angular_acceleration: dw,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::math::skew;
    use std::path::Path;

    /// Central finite differences (step 1e-5 s) of the state function `f` at
    /// `t` against its velocity, acceleration, angular velocity (from
    /// `dR/dt R^T`) and angular acceleration, to 1e-7 relative.
    pub(crate) fn check_derivatives(f: impl Fn(Real) -> State, t: Real) {
        let h = 1e-5;
        let (a, s, b) = (f(t - h), f(t), f(t + h));
        let close = |fd: Vec3, x: Vec3, what: &str| {
            assert!(
                (fd - x).norm() <= 1e-7 * (1.0 + x.norm()),
                "t = {t}: {what} {x} vs finite difference {fd}"
            );
        };
        let d = |x: Vec3, y: Vec3| (y - x) / (2.0 * h);
        close(d(a.position, b.position), s.velocity, "v");
        close(d(a.velocity, b.velocity), s.acceleration, "a");
        close(
            d(a.angular_velocity, b.angular_velocity),
            s.angular_acceleration,
            "dw",
        );
        let rdot = (b.rotation() - a.rotation()) / (2.0 * h);
        let w = rdot * s.rotation().transpose();
        assert!(
            (w - skew(&s.angular_velocity)).norm() <= 1e-7 * (1.0 + s.angular_velocity.norm()),
            "t = {t}: w {} vs dR/dt R^T {w}",
            s.angular_velocity
        );
        // dR/dt R^T is skew-symmetric: the orientation stays a rotation.
        assert!((w + w.transpose()).norm() < 1e-7);
    }

    #[test]
    fn the_derivative_check_can_fail() {
        let m = Sinusoid::new(
            [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
            [0.01, 0.0, 0.0, 0.1, 0.2, 0.0],
            [1.0, 0.0, 0.0, 0.5, 0.3, 0.0],
            [0.0; 6],
            1.0,
        );
        type Corrupt = fn(&mut State);
        let corruptions: [Corrupt; 4] = [
            |s| s.velocity *= 1.0 + 1e-5,
            |s| s.acceleration.x += 1e-5,
            |s| s.angular_velocity = -s.angular_velocity,
            |s| s.angular_acceleration.y += 1e-5,
        ];
        for corrupt in corruptions {
            let bad = std::panic::catch_unwind(|| {
                check_derivatives(
                    |t| {
                        let mut s = m.state_at(t);
                        corrupt(&mut s);
                        s
                    },
                    0.3,
                )
            });
            assert!(bad.is_err());
        }
        check_derivatives(|t| m.state_at(t), 0.3);
    }

    const HOME: [Real; 6] = [0.0, 0.0, 0.533, 0.0, 0.0, 0.0];

    fn parse_in(text: &str, start: Start, dir: &Path) -> Result<Trajectory, ModelError> {
        let table: toml::Table = text.parse().expect("test TOML");
        let file = Path::new("workload.toml");
        Trajectory::from_table(
            TableReader::new(file, "trajectories[1]".into(), &table),
            start,
            &DataDir {
                base: dir,
                files: &crate::files::CsvFiles,
            },
            &mut segments::MAX_STEPS.clone(),
        )
    }

    fn parse(text: &str) -> Result<Trajectory, ModelError> {
        parse_in(text, Some(HOME), Path::new("."))
    }

    /// The error's field and problem.
    fn error(text: &str) -> (String, String) {
        match parse(text) {
            Err(ModelError::Field { field, problem, .. }) => (field, problem),
            Err(e) => panic!("unexpected error {e}"),
            Ok(t) => panic!("parsed {t:?}"),
        }
    }

    const PAPER: &str = r#"
        name = "paper"
        kind = "segments"
        rate = 100
        [[segments]]
        duration = 2.0
        acceleration = [0.01, 0.05, 0.0, 0.0, 0.0, 0.0]
        [[segments]]
        duration = 2
        acceleration = [-0.01, 0.05, 0, 0, 0, 0]
    "#;

    const QUINTIC: &str = r#"
        name = "pick"
        kind = "quintic"
        rate = 50
        duration = 0.5
        [[moves]]
        pose = [0.05, 0.0, 0.55, 0.0, 0.1, 0.0]
        [[moves]]
        pose = [0.0, 0.05, 0.5, 0.1, 0.0, 0.3]
        duration = 1.0
    "#;

    const CIRCLE: &str = r#"
        name = "helix"
        kind = "circle"
        rate = 200
        centre = [0.0, 0.0, 0.5]
        radius = 0.05
        axis = [0, 0, 2]
        speed = 0.1
        turns = 1.5
        rise = 0.01
        orientation = [0.0, 0.0, 0.2]
        ramp = 0.5
    "#;

    const SINUSOID: &str = r#"
        name = "shake"
        kind = "sinusoid"
        rate = 1000
        amplitude = [0.01, 0, 0, 0, 0, 0.1]
        frequency = [2, 0, 0, 0, 0, 1.5]
        phase = [0, 0, 0, 0, 0, 1.0]
        duration = 2.5
    "#;

    #[test]
    fn each_kind_parses() {
        let t = parse(PAPER).unwrap();
        assert_eq!(
            (t.name.as_str(), t.kind(), t.rate),
            ("paper", "segments", 100.0)
        );
        assert_eq!((t.duration(), t.sample_count()), (4.0, 401));
        let (time, s) = t.sample(400);
        assert_eq!(time, 4.0);
        assert!((s.position - Vec3::new(0.04, 0.4, 0.533)).norm() < 1e-15);
        assert!((s.velocity - Vec3::new(0.0, 0.2, 0.0)).norm() < 1e-15);

        let t = parse(QUINTIC).unwrap();
        assert_eq!(
            (t.kind(), t.duration(), t.sample_count()),
            ("quintic", 1.5, 76)
        );
        assert_eq!(t.sample(0).1.position, Vec3::new(0.0, 0.0, 0.533));
        assert_eq!(t.state_at(0.5).position, Vec3::new(0.05, 0.0, 0.55));
        assert_eq!(t.sample(75).1.orientation, Vec3::new(0.1, 0.0, 0.3));

        let t = parse(CIRCLE).unwrap();
        let k = 0.01 / (2.0 * std::f64::consts::PI);
        let omega = 0.1 / 0.05f64.hypot(k);
        let expected = 1.5 * 2.0 * std::f64::consts::PI / omega + 0.5;
        assert!((t.duration() - expected).abs() < 1e-15);
        assert_eq!(t.sample(0).1.position, Vec3::new(0.05, 0.0, 0.5));
        let cruise = t.state_at(1.0).velocity.norm();
        assert!((cruise - 0.1).abs() < 1e-15, "{cruise}");

        let t = parse(SINUSOID).unwrap();
        assert_eq!((t.kind(), t.sample_count()), ("sinusoid", 2501));
        let s = t.sample(100).1;
        assert!(
            (s.position.x - 0.01 * (2.0 * std::f64::consts::PI * 2.0 * 0.1).sin()).abs() < 1e-17
        );
        assert_eq!(s.position.z, 0.533);
    }

    #[test]
    fn sampling_follows_the_rate() {
        let t = parse(&PAPER.replace("rate = 100", "rate = 30")).unwrap();
        // 4 s at 30 Hz: 121 samples, the last at exactly 4 s.
        assert_eq!(t.sample_count(), 121);
        assert_eq!(t.sample_time(120), 120.0 / 30.0);
        assert_eq!(t.sample_time(7), 7.0 / 30.0);
        assert_eq!(t.samples().len(), 121);
        let t = parse(&PAPER.replace("rate = 100", "rate = 0.7")).unwrap();
        assert_eq!(t.sample_count(), 3); // 0, 1/0.7, 2/0.7 <= 4 < 3/0.7
    }

    #[test]
    fn file_trajectories_sample_their_rows() {
        let dir = tempfile::tempdir().unwrap();
        let header = State::COLUMNS.join(",");
        let row = |k: usize| {
            (0..18)
                .map(|c| format!("{}", (k * 18 + c) as f64 * 0.01))
                .collect::<Vec<_>>()
                .join(",")
        };
        let body: String = (0..3).map(|k| row(k) + "\n").collect();
        std::fs::write(dir.path().join("plain.csv"), format!("{header}\n{body}")).unwrap();
        let timed: String = [0.5, 0.75, 1.25]
            .iter()
            .enumerate()
            .map(|(k, t)| format!("{t},{}\n", row(k)))
            .collect();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        std::fs::write(
            dir.path().join("sub/timed.csv"),
            format!("t,{header}\n{timed}"),
        )
        .unwrap();

        let file = |rest: &str| format!("name = \"f\"\nkind = \"file\"\n{rest}");
        let t = parse_in(&file("path = \"plain.csv\"\nrate = 10"), None, dir.path()).unwrap();
        assert_eq!((t.kind(), t.sample_count(), t.rate), ("file", 3, 10.0));
        assert!((t.duration() - 0.2).abs() < 1e-15);
        let (time, s) = t.sample(2);
        assert_eq!(time, 0.2);
        assert_eq!(s.to_array()[0], 36.0 * 0.01);
        assert_eq!(s.to_array()[17], 53.0 * 0.01);
        assert_eq!(t.state_at(0.15).to_array()[0], 18.0 * 0.01); // held
        assert_eq!(t.state_at(0.2).to_array()[0], 36.0 * 0.01);
        assert_eq!(t.state_at(-1.0).to_array()[0], 0.0);
        // Found by fuzzing: the row index overflowed past t * rate = 2^64.
        for late in [1e300, f64::INFINITY] {
            assert_eq!(t.state_at(late).to_array()[0], 36.0 * 0.01);
        }

        let t = parse_in(&file("path = \"sub/timed.csv\""), None, dir.path()).unwrap();
        assert_eq!(t.sample_count(), 3);
        assert_eq!(t.sample(1).0, 0.75);
        assert_eq!(t.sample(1).1.position.x, 18.0 * 0.01);
        assert_eq!(t.state_at(1.0).position.x, 18.0 * 0.01);
        assert_eq!(t.duration(), 0.75);
        assert_eq!(t.rate, 2.0 / 0.75);

        // No `t` column and no rate.
        match parse_in(&file("path = \"plain.csv\""), None, dir.path()) {
            Err(ModelError::Field { field, problem, .. }) => {
                assert_eq!(field, "trajectories[1].rate");
                assert!(problem.contains("no `t` column"), "{problem}");
            }
            other => panic!("{other:?}"),
        }
        // A missing file: the I/O error, on the `path` field.
        match parse_in(&file("path = \"nope.csv\"\nrate = 5"), None, dir.path()) {
            Err(ModelError::Field { field, problem, .. }) => {
                assert_eq!(field, "trajectories[1].path");
                assert!(problem.contains("nope.csv"), "{problem}");
            }
            other => panic!("{other:?}"),
        }
        // Time going back.
        let back = timed.replace("1.25,", "0.6,");
        std::fs::write(dir.path().join("back.csv"), format!("t,{header}\n{back}")).unwrap();
        match parse_in(&file("path = \"back.csv\""), None, dir.path()) {
            Err(ModelError::Field { field, problem, .. }) => {
                assert_eq!(field, "trajectories[1].path");
                assert!(problem.contains("row 3"), "{problem}");
            }
            other => panic!("{other:?}"),
        }
        // A file trajectory takes no motion keys.
        let (field, _) = match parse_in(
            &file("path = \"plain.csv\"\nrate = 5\nduration = 1"),
            None,
            dir.path(),
        ) {
            Err(ModelError::Field { field, problem, .. }) => (field, problem),
            other => panic!("{other:?}"),
        };
        assert_eq!(field, "trajectories[1].duration");
    }

    #[test]
    fn the_papers_segments_reproduce_its_state_file() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../workloads");
        let text = "name = \"paper-file\"\nkind = \"file\"\npath = \"states/seed-paper.csv\"";
        let file = parse_in(text, None, &dir).unwrap();
        let segments = parse(PAPER).unwrap();
        assert_eq!(file.sample_count(), segments.sample_count());
        for k in 0..file.sample_count() {
            let (tf, sf) = file.sample(k);
            let (ts, ss) = segments.sample(k);
            assert!((tf - ts).abs() < 1e-12, "sample {k}");
            let (a, b) = (sf.to_array(), ss.to_array());
            for c in 0..18 {
                assert!(
                    (a[c] - b[c]).abs() < 1e-12,
                    "sample {k}, {}: {} vs {}",
                    State::COLUMNS[c],
                    a[c],
                    b[c]
                );
            }
        }
    }

    #[test]
    fn bad_inputs_name_the_field() {
        let cases: &[(&str, &str, &str, &str)] = &[
            // (text, replaced, by, field)
            (
                PAPER,
                "duration = 2\n",
                "duration = -2\n",
                "trajectories[1].segments[2].duration",
            ),
            (
                PAPER,
                "duration = 2\n",
                "\n",
                "trajectories[1].segments[2].duration",
            ),
            (
                PAPER,
                "duration = 2\n",
                "duration = 2\njerk = 1\n",
                "trajectories[1].segments[2].jerk",
            ),
            (
                PAPER,
                "[-0.01, 0.05, 0, 0, 0, 0]",
                "[-0.01, 0.05, 0]",
                "trajectories[1].segments[2].acceleration",
            ),
            (
                PAPER,
                "acceleration = [-0.01, 0.05, 0, 0, 0, 0]",
                "",
                "trajectories[1].segments[2].acceleration",
            ),
            (
                PAPER,
                "[0.01, 0.05, 0.0, 0.0, 0.0, 0.0]",
                "[0.01, 0.05, 0.0, 0.0, 0.0, nan]",
                "trajectories[1].segments[1].acceleration[5]",
            ),
            (PAPER, "rate = 100", "rate = 0", "trajectories[1].rate"),
            (PAPER, "rate = 100", "", "trajectories[1].rate"),
            (
                PAPER,
                "kind = \"segments\"",
                "kind = \"spline\"",
                "trajectories[1].kind",
            ),
            (PAPER, "kind = \"segments\"", "", "trajectories[1].kind"),
            (PAPER, "name = \"paper\"", "", "trajectories[1].name"),
            (
                PAPER,
                "name = \"paper\"",
                "name = 3",
                "trajectories[1].name",
            ),
            (
                PAPER,
                "rate = 100",
                "rate = 100\nstart = [0, 0, 0.5]",
                "trajectories[1].start",
            ),
            (
                PAPER,
                "rate = 100",
                "rate = 100\nstart_velocity = [0, 0, 0, 0, 0, 0, 0]",
                "trajectories[1].start_velocity",
            ),
            (
                PAPER,
                "rate = 100",
                "rate = 100\nradius = 0.1",
                "trajectories[1].radius",
            ),
            (
                QUINTIC,
                "duration = 0.5\n",
                "duration = -0.5\n",
                "trajectories[1].duration",
            ),
            (
                QUINTIC,
                "duration = 0.5\n",
                "",
                "trajectories[1].moves[1].duration",
            ),
            (
                QUINTIC,
                "duration = 1.0",
                "duration = 0",
                "trajectories[1].moves[2].duration",
            ),
            (
                QUINTIC,
                "pose = [0.0, 0.05, 0.5, 0.1, 0.0, 0.3]",
                "",
                "trajectories[1].moves[2].pose",
            ),
            (
                QUINTIC,
                "pose = [0.0, 0.05, 0.5, 0.1, 0.0, 0.3]",
                "pose = [0.0, 0.05, 0.5]",
                "trajectories[1].moves[2].pose",
            ),
            (
                QUINTIC,
                "duration = 1.0",
                "duration = 1.0\nvelocity = 1",
                "trajectories[1].moves[2].velocity",
            ),
            (CIRCLE, "radius = 0.05", "", "trajectories[1].radius"),
            (
                CIRCLE,
                "radius = 0.05",
                "radius = -0.05",
                "trajectories[1].radius",
            ),
            (
                CIRCLE,
                "centre = [0.0, 0.0, 0.5]",
                "",
                "trajectories[1].centre",
            ),
            (
                CIRCLE,
                "axis = [0, 0, 2]",
                "axis = [0, 0, 0]",
                "trajectories[1].axis",
            ),
            (CIRCLE, "speed = 0.1", "", "trajectories[1].period"),
            (
                CIRCLE,
                "speed = 0.1",
                "speed = 0.1\nperiod = 2",
                "trajectories[1].speed",
            ),
            (
                CIRCLE,
                "speed = 0.1",
                "period = -2",
                "trajectories[1].period",
            ),
            (CIRCLE, "turns = 1.5", "turns = 0", "trajectories[1].turns"),
            (CIRCLE, "ramp = 0.5", "ramp = -0.5", "trajectories[1].ramp"),
            (CIRCLE, "ramp = 0.5", "ramp = 50", "trajectories[1].ramp"),
            (
                CIRCLE,
                "orientation = [0.0, 0.0, 0.2]",
                "orientation = [0.0, 0.2]",
                "trajectories[1].orientation",
            ),
            (
                CIRCLE,
                "rise = 0.01",
                "rise = 0.01\nphase = 1",
                "trajectories[1].phase",
            ),
            (SINUSOID, "duration = 2.5", "", "trajectories[1].duration"),
            (
                SINUSOID,
                "duration = 2.5",
                "duration = -1",
                "trajectories[1].duration",
            ),
            (
                SINUSOID,
                "amplitude = [0.01, 0, 0, 0, 0, 0.1]",
                "",
                "trajectories[1].amplitude",
            ),
            (
                SINUSOID,
                "frequency = [2, 0, 0, 0, 0, 1.5]",
                "frequency = [2, 0, 0, 0, 0]",
                "trajectories[1].frequency",
            ),
            (
                SINUSOID,
                "frequency = [2, 0, 0, 0, 0, 1.5]",
                "frequency = [2, 0, 0, -1, 0, 1.5]",
                "trajectories[1].frequency[3]",
            ),
            (
                SINUSOID,
                "phase = [0, 0, 0, 0, 0, 1.0]",
                "phase = \"zero\"",
                "trajectories[1].phase",
            ),
        ];
        for &(text, from, to, field) in cases {
            assert!(text.contains(from), "{from}");
            let (got, problem) = error(&text.replacen(from, to, 1));
            assert_eq!(got, field, "{from} -> {to}: {problem}");
        }
        // Without a home pose a missing start is an error.
        match parse_in(PAPER, None, Path::new(".")) {
            Err(ModelError::Field { field, .. }) => assert_eq!(field, "trajectories[1].start"),
            other => panic!("{other:?}"),
        }
        match parse_in(SINUSOID, None, Path::new(".")) {
            Err(ModelError::Field { field, .. }) => assert_eq!(field, "trajectories[1].centre"),
            other => panic!("{other:?}"),
        }
        // No segments at all.
        let (field, _) = error(&PAPER[..PAPER.find("[[segments]]").unwrap()]);
        assert_eq!(field, "trajectories[1].segments");
        let (field, _) = error(&format!(
            "{}segments = []",
            &PAPER[..PAPER.find("[[segments]]").unwrap()]
        ));
        assert_eq!(field, "trajectories[1].segments");
    }
}
