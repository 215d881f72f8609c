//! Payload variants evaluated together (shared `tau_0` and regressor, one
//! 6x10 product per variant) equal each variant evaluated on its own by
//! the full inverse model, to 1e-12 relative.

use std::path::Path;

use pardyn::envelope::{CaseEnvelope, Demand, Place};
use pardyn::exec::payload_sweep::{payload_variant_envelopes, PayloadVariants};
use pardyn::math::{Mat3, Real, Vec3, LEGS};
use pardyn::model::RigidBody;
use pardyn::workload::Workload;
use pardyn::{inverse_dynamics, Robot, State};

fn workload() -> Workload {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/sizing-industrial.toml");
    Workload::from_file(&path, &pardyn::io::TableFiles).unwrap_or_else(|e| panic!("{e}"))
}

/// Twelve payloads: none, and blocks of every shape (centres of mass and
/// full, non-diagonal inertias all different).
fn payloads() -> Vec<Option<RigidBody>> {
    let mut out = vec![None];
    for k in 1..12 {
        let x = k as Real / 11.0;
        let m = 90.0 * k as Real;
        let (s3, c11) = ((3.0 * x).sin(), (11.0 * x).cos());
        let i = Mat3::new(
            0.12 + 0.05 * x,
            0.01 * s3,
            -0.02 * x,
            0.01 * s3,
            0.13 - 0.04 * x * x,
            0.015 * c11,
            -0.02 * x,
            0.015 * c11,
            0.16 + 0.03 * (2.0 * x).sin(),
        ) * m;
        out.push(Some(RigidBody {
            mass: m,
            com: Vec3::new(
                0.1 * (7.0 * x).sin(),
                0.1 * (5.0 * x).cos(),
                0.2 + 0.2 * x * x,
            ),
            inertia: i,
        }));
    }
    out
}

/// Each variant on its own: the full inverse model and `CaseEnvelope::add`.
fn one_by_one(
    robot: &Robot,
    payload: Option<RigidBody>,
    n: u64,
    motion: &dyn Fn(u64) -> (Place, State),
) -> CaseEnvelope {
    let robot = robot.with_payload(payload);
    let mut e = CaseEnvelope::default();
    for k in 0..n {
        let (place, state) = motion(k);
        let out = inverse_dynamics(&robot, &state);
        let d: [Demand; LEGS] = std::array::from_fn(|i| Demand {
            q: out.q[i],
            qd: out.qd[i],
            tau_lo: out.tau[i],
            tau_hi: out.tau[i],
        });
        e.add(out.status, &d, &place);
    }
    e
}

/// Relative agreement: each statistic against its own size, the signed
/// extremes against the actuator's peak |tau| (they may be near zero).
fn assert_same(a: &CaseEnvelope, b: &CaseEnvelope, what: &str) {
    assert_eq!(a.counts, b.counts, "{what}");
    for i in 0..LEGS {
        let (x, y) = (&a.actuators[i], &b.actuators[i]);
        let scale = y.peak_abs_tau;
        let close = |p: Real, q: Real, s: Real| (p - q).abs() <= 1e-12 * s;
        assert!(close(x.min_tau, y.min_tau, scale), "{what} {i} min");
        assert!(close(x.max_tau, y.max_tau, scale), "{what} {i} max");
        assert!(
            close(x.peak_abs_tau, y.peak_abs_tau, scale),
            "{what} {i} peak"
        );
        assert!(
            close(x.sum_sq_tau, y.sum_sq_tau, y.sum_sq_tau),
            "{what} {i} sum of squares"
        );
        assert!(
            close(x.peak_power, y.peak_power, y.peak_power),
            "{what} {i} power"
        );
        // Grid poses have no time (NaN), so compare its bits.
        assert_eq!(
            x.peak_place.pose, y.peak_place.pose,
            "{what} {i} peak place"
        );
        assert_eq!(
            x.peak_place.t.to_bits(),
            y.peak_place.t.to_bits(),
            "{what} {i} peak time"
        );
        for (p, q) in [
            (x.q_min, y.q_min),
            (x.q_max, y.q_max),
            (x.peak_abs_qd, y.peak_abs_qd),
        ] {
            assert!(
                close(p, q, q.abs()),
                "{what} {i} stroke or speed: {p} vs {q}"
            );
        }
    }
}

#[test]
fn variants_of_a_trajectory_equal_each_variant_on_its_own() {
    let w = workload();
    let trajectory = &w.trajectories[0];
    let motion = |k: u64| {
        let (t, s) = trajectory.sample(k as usize);
        let a = s.to_array();
        (
            Place {
                t,
                pose: std::array::from_fn(|j| a[j]),
            },
            s,
        )
    };
    let n = trajectory.sample_count() as u64;
    // Of every shape (full rank), the workload's range of one shape (rank
    // 1, with an empty platform among them), and no payload at all (rank 0).
    let range: Vec<Option<RigidBody>> = w.payloads.iter().map(|p| p.body).collect();
    for (payloads, rank) in [(payloads(), 10), (range, 1), (vec![None, None], 0)] {
        let variants = PayloadVariants::new(&w.robot, &payloads);
        assert_eq!(variants.rank(), rank);
        let together = payload_variant_envelopes(&variants, n, motion);
        assert_eq!(together.len(), payloads.len());
        for (v, p) in payloads.iter().enumerate() {
            let alone = one_by_one(&w.robot, *p, n, &motion);
            assert!(alone.ok() == n && alone.actuators[0].peak_abs_tau > 0.0);
            assert_same(&together[v], &alone, &format!("rank {rank}, variant {v}"));
        }
    }
}

#[test]
fn variants_of_a_grid_keep_the_statuses_of_each_pose() {
    let w = workload();
    // The box, widened in z until its top and bottom layers leave the stroke.
    let mut sweep = w.workspaces[0].clone();
    sweep.axes[2].lo = 0.9;
    sweep.axes[2].hi = 1.9;
    let lift = State {
        acceleration: Vec3::new(1.0, 0.0, 4.0),
        angular_acceleration: Vec3::new(0.0, 0.5, 2.0),
        angular_velocity: Vec3::new(0.1, 0.0, 0.3),
        ..State::default()
    };
    let motion = |k: u64| {
        let pose = sweep.pose(k);
        let a = pose.to_array();
        let state = State {
            position: pose.position,
            orientation: pose.orientation,
            ..lift
        };
        (
            Place {
                t: Real::NAN,
                pose: std::array::from_fn(|j| a[j]),
            },
            state,
        )
    };
    let payloads = payloads();
    let together = payload_variant_envelopes(
        &PayloadVariants::new(&w.robot, &payloads),
        sweep.poses(),
        motion,
    );
    for (v, p) in payloads.iter().enumerate() {
        let alone = one_by_one(&w.robot, *p, sweep.poses(), &motion);
        assert!(
            alone.ok() > 0 && alone.ok() < sweep.poses(),
            "some poses fail"
        );
        assert_same(&together[v], &alone, &format!("variant {v}"));
    }
}

/// 64 samples of a shipped robot moving about its home (translating only
/// if `turning` is false) through the payload sweep equal each variant on
/// its own.
fn variants_about_home_equal_each_variant_on_its_own(name: &str, turning: bool) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("workloads/robots/{name}.toml"));
    let robot = Robot::from_file(&path).expect(name);
    let home = robot.home.expect("a home");
    let spin = if turning { 1.0 } else { 0.0 };
    let motion = |k: u64| {
        let f = k as Real / 64.0;
        let state = State {
            position: Vec3::new(home[0] + 0.01 * f.sin(), home[1], home[2] + 0.005 * f),
            orientation: Vec3::new(home[3], home[4] + spin * 0.02 * f.cos(), home[5]),
            velocity: Vec3::new(0.05, -0.02, 0.01),
            angular_velocity: Vec3::new(0.1, 0.2, -0.1) * spin,
            acceleration: Vec3::new(0.5, 1.0, -2.0),
            angular_acceleration: Vec3::new(1.0, -0.5, 0.3) * spin,
        };
        let a = state.to_array();
        (
            Place {
                t: k as Real,
                pose: std::array::from_fn(|j| a[j]),
            },
            state,
        )
    };
    let payloads = payloads();
    let variants = PayloadVariants::new(&robot, &payloads);
    assert_eq!(variants.rank(), 10);
    let together = payload_variant_envelopes(&variants, 64, motion);
    for (v, p) in payloads.iter().enumerate() {
        let alone = one_by_one(&robot, *p, 64, &motion);
        assert_eq!(alone.ok(), 64);
        assert_same(&together[v], &alone, &format!("{name} variant {v}"));
    }
}

/// A 6-RUS, its shared part from the kernel's RUS legs.
#[test]
fn variants_on_a_rus_robot_equal_each_variant_on_its_own() {
    variants_about_home_equal_each_variant_on_its_own("rus", true);
}

/// Robots without a batched form (fewer than six degrees of freedom) take
/// the MDH chains and the regressor: the 3-UPU, translating.
#[test]
fn variants_on_a_translational_robot_equal_each_variant_on_its_own() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/robots/tsai-3upu.toml");
    let robot = Robot::from_file(&path).expect("3-UPU robot");
    assert!(pardyn::kernel::KernelModel::new(&robot).is_none());
    variants_about_home_equal_each_variant_on_its_own("tsai-3upu", false);
}

/// Feeding the sweep by columns (`add_columns`, in uneven pieces, between
/// single samples) gives, bit for bit, the envelopes of feeding it sample
/// by sample (`add`), and ending blocks (`end_block`, as `pardyn run`
/// does over a stripe) those of the blocks' own envelopes merged: with the
/// kernel on the industrial hexapod (some grid poses out of stroke) and on
/// a 6-RUS, and on the chains of the 3-UPU.
#[test]
fn variants_fed_by_columns_equal_variants_fed_sample_by_sample() {
    use pardyn::dynamics::Workspace;
    use pardyn::exec::payload_sweep::VariantEnvelopes;
    let w = workload();
    let mut sweep = w.workspaces[0].clone();
    sweep.axes[2].lo = 0.9;
    sweep.axes[2].hi = 1.9;
    let moving = |pose: State| State {
        velocity: Vec3::new(0.1, -0.2, 0.05),
        acceleration: Vec3::new(1.0, 0.0, 4.0),
        angular_velocity: Vec3::new(0.1, 0.0, 0.3),
        angular_acceleration: Vec3::new(0.0, 0.5, 2.0),
        ..pose
    };
    let grid: Vec<State> = (0..sweep.poses()).map(|k| moving(sweep.pose(k))).collect();
    let rus =
        Robot::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/robots/rus.toml"))
            .expect("rus robot");
    let home = rus.home.expect("the RUS robot has a home");
    let around: Vec<State> = (0..150)
        .map(|k| {
            let f = k as Real / 64.0;
            moving(State::at_rest(
                Vec3::new(home[0] + 0.01 * f.sin(), home[1], home[2] + 0.005 * f),
                Vec3::new(home[3], home[4] + 0.02 * f.cos(), home[5]),
            ))
        })
        .collect();
    let tsai = Robot::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/robots/tsai-3upu.toml"),
    )
    .expect("3-UPU robot");
    let home = tsai.home.expect("the 3-UPU robot has a home");
    let translating: Vec<State> = (0..150)
        .map(|k| {
            let f = k as Real / 64.0;
            State {
                position: Vec3::new(home[0] + 0.01 * f.sin(), home[1], home[2] + 0.005 * f),
                orientation: Vec3::new(home[3], home[4], home[5]),
                velocity: Vec3::new(0.1, -0.2, 0.05),
                acceleration: Vec3::new(1.0, 0.0, 4.0),
                ..State::default()
            }
        })
        .collect();
    for (robot, states, some_fail) in [
        (&w.robot, &grid, true),
        (&rus, &around, false),
        (&tsai, &translating, false),
    ] {
        let variants = PayloadVariants::new(robot, &payloads());
        let columns: Vec<Vec<Real>> = (0..18)
            .map(|c| states.iter().map(|s| s.to_array()[c]).collect())
            .collect();
        let mut ws = Workspace::default();
        let mut one = VariantEnvelopes::new(variants.len());
        for (k, s) in states.iter().enumerate() {
            one.add(&variants, &mut ws, k as u64, s);
        }
        let mut pieces = VariantEnvelopes::new(variants.len());
        let mut row = 0;
        for (k, len) in [3, 100, 1, 64, 200, 7].into_iter().cycle().enumerate() {
            if row >= states.len() {
                break;
            }
            let end = (row + len).min(states.len());
            if k % 2 == 1 {
                let piece = std::array::from_fn(|c| &columns[c][row..end]);
                pieces.add_columns(&variants, &mut ws, row as u64, piece);
            } else {
                for (j, s) in states.iter().enumerate().take(end).skip(row) {
                    pieces.add(&variants, &mut ws, j as u64, s);
                }
            }
            row = end;
        }
        let place = |k: u64| Place {
            t: k as Real,
            pose: [0.0; 6],
        };
        let ok = one.envelope(&variants, 0, place).ok();
        assert!(ok > 0 && (ok < states.len() as u64) == some_fail, "{ok} ok");
        for v in 0..variants.len() {
            assert_eq!(
                format!("{:?}", one.envelope(&variants, v, place)),
                format!("{:?}", pieces.envelope(&variants, v, place)),
                "{} variant {v}",
                robot.name
            );
        }
        // Blocks of 70 samples: each block's envelope on its own, merged
        // in order, against one accumulator whose blocks end
        // (`end_block`), its extremes running over all of them.
        let mut merged = vec![CaseEnvelope::default(); variants.len()];
        let mut running = VariantEnvelopes::new(variants.len());
        let mut fresh = VariantEnvelopes::new(variants.len());
        for start in (0..states.len()).step_by(70) {
            let end = (start + 70).min(states.len());
            let block = std::array::from_fn(|c| &columns[c][start..end]);
            fresh.reset(variants.len());
            fresh.add_columns(&variants, &mut ws, start as u64, block);
            for (v, e) in merged.iter_mut().enumerate() {
                e.merge(&fresh.envelope(&variants, v, place));
            }
            running.add_columns(&variants, &mut ws, start as u64, block);
            running.end_block(&variants);
        }
        for (v, e) in merged.iter().enumerate() {
            assert_eq!(
                format!("{e:?}"),
                format!("{:?}", running.envelope(&variants, v, place)),
                "{} variant {v}: blocks ended against blocks merged",
                robot.name
            );
        }
    }
}
