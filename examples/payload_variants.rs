//! How much 100 payload variants of one trajectory cost against one, on one
//! thread: `cargo run --release --example payload_variants [REPEATS]`. One
//! variant is timed through the scalar full model (the MDH chains) and
//! through the batched SIMD kernel (what the sweep's shared part is built
//! on for this 6-UPS robot).
//!
//! The trajectory is `pick-and-place` of `workloads/sizing-industrial.toml`
//! (1,201 samples), its states generated beforehand so that only the
//! dynamics and the envelope reduction are timed. Each measurement is taken
//! REPEATS times (default 21) in turn (A B C D A B C D ...), so that a busy
//! machine slows all of them alike; printed are the fastest and the median
//! of each, and the ratios of both.

use std::path::Path;
use std::time::Instant;

use pardyn::dynamics::{inverse_dynamics_with, Workspace};
use pardyn::envelope::{CaseEnvelope, Demand, Place};
use pardyn::exec::payload_sweep::{PayloadVariants, VariantEnvelopes};
use pardyn::exec::BatchScratch;
use pardyn::kernel::KernelModel;
use pardyn::math::{Mat3, Real, Vec3, LEGS};
use pardyn::model::RigidBody;
use pardyn::workload::Workload;
use pardyn::{Robot, State};

fn payloads(n: usize) -> Vec<Option<RigidBody>> {
    (0..n)
        .map(|k| {
            let m = 10.0 + 990.0 * k as Real / n.max(2) as Real;
            Some(RigidBody {
                mass: m,
                com: Vec3::new(0.0, 0.0, 0.30),
                inertia: Mat3::from_diagonal(&Vec3::new(0.1225, 0.1225, 0.1225)) * m,
            })
        })
        .collect()
}

/// Payloads of every shape: centres of mass and inertias all different, so
/// that the variants span all ten parameters.
fn payloads_of_every_shape(n: usize) -> Vec<Option<RigidBody>> {
    (0..n)
        .map(|k| {
            let x = k as Real / n as Real;
            let m = 10.0 + 990.0 * x;
            let c = Vec3::new(
                0.1 * (7.0 * x).sin(),
                0.1 * (5.0 * x).cos(),
                0.2 + 0.2 * x * x,
            );
            let i = Mat3::new(
                0.12 + 0.05 * x,
                0.01 * (3.0 * x).sin(),
                -0.02 * x,
                0.01 * (3.0 * x).sin(),
                0.13 - 0.04 * x * x,
                0.015 * (11.0 * x).cos(),
                -0.02 * x,
                0.015 * (11.0 * x).cos(),
                0.16 + 0.03 * (2.0 * x).sin(),
            ) * m;
            Some(RigidBody {
                mass: m,
                com: c,
                inertia: i,
            })
        })
        .collect()
}

/// The existing path: every variant through the full inverse model.
fn each_alone(robots: &[Robot], states: &[State]) -> Real {
    let mut ws = Workspace::default();
    let mut check = 0.0;
    for robot in robots {
        let mut e = CaseEnvelope::default();
        for (k, s) in states.iter().enumerate() {
            let out = inverse_dynamics_with(robot, &mut ws, s);
            let d: [Demand; LEGS] = std::array::from_fn(|i| Demand {
                q: out.q[i],
                qd: out.qd[i],
                tau_lo: out.tau[i],
                tau_hi: out.tau[i],
            });
            let place = Place {
                t: k as Real,
                pose: [0.0; 6],
            };
            e.add(out.status, &d, &place);
        }
        check += e.actuators[0].peak_abs_tau;
    }
    check
}

/// One variant through the batched SIMD kernel (what `pardyn run` uses for
/// 6-UPS trajectories), in chunks of 1,024 as `run` does.
fn batched_one(model: &KernelModel, states: &[State]) -> Real {
    let mut batch = BatchScratch::default();
    let mut e = CaseEnvelope::default();
    for (c, chunk) in states.chunks(1024).enumerate() {
        batch.resize(chunk.len());
        for (row, s) in chunk.iter().enumerate() {
            batch.set(row, s);
        }
        batch.run(model, pardyn::kernel::Condition::Omitted);
        let o = &batch.out;
        for row in 0..chunk.len() {
            let d: [Demand; LEGS] = std::array::from_fn(|i| Demand {
                q: o.q[i][row],
                qd: o.qd[i][row],
                tau_lo: o.tau[i][row],
                tau_hi: o.tau[i][row],
            });
            let place = Place {
                t: (c * 1024 + row) as Real,
                pose: [0.0; 6],
            };
            e.add(o.status[row], &d, &place);
        }
    }
    e.actuators[0].peak_abs_tau
}

/// The payload sweep: shared part once per sample, each variant a 6x10 product.
fn together(variants: &PayloadVariants, states: &[State]) -> Real {
    let mut ws = Workspace::default();
    let mut acc = VariantEnvelopes::new(variants.len());
    for (k, s) in states.iter().enumerate() {
        acc.add(variants, &mut ws, k as u64, s);
    }
    let place = |k: u64| Place {
        t: k as Real,
        pose: [0.0; 6],
    };
    (0..variants.len())
        .map(|v| acc.envelope(variants, v, place).actuators[0].peak_abs_tau)
        .sum()
}

fn seconds(f: impl FnOnce() -> Real) -> Real {
    let start = Instant::now();
    std::hint::black_box(f());
    start.elapsed().as_secs_f64()
}

/// Fastest and median.
fn summary(mut x: Vec<Real>) -> (Real, Real) {
    x.sort_by(|a, b| a.total_cmp(b));
    (x[0], x[x.len() / 2])
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let repeats: usize = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 21,
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/sizing-industrial.toml");
    let w = Workload::from_file(&path, &pardyn::io::TableFiles)?;
    let t = &w.trajectories[0];
    let states: Vec<State> = (0..t.sample_count()).map(|k| t.sample(k).1).collect();
    let one = payloads(1);
    let hundred = payloads(100);
    let robots_one: Vec<Robot> = one.iter().map(|p| w.robot.with_payload(*p)).collect();
    let robots_hundred: Vec<Robot> = hundred.iter().map(|p| w.robot.with_payload(*p)).collect();
    let v1 = PayloadVariants::new(&w.robot, &one);
    let v100 = PayloadVariants::new(&w.robot, &hundred);
    let v100_general = PayloadVariants::new(&w.robot, &payloads_of_every_shape(100));
    let kernel = KernelModel::new(&robots_one[0]).ok_or("the industrial robot is a 6-UPS")?;
    let mut times: [Vec<Real>; 6] = Default::default();
    for _ in 0..repeats {
        times[0].push(seconds(|| each_alone(&robots_one, &states)));
        times[1].push(seconds(|| together(&v1, &states)));
        times[2].push(seconds(|| together(&v100, &states)));
        times[3].push(seconds(|| each_alone(&robots_hundred, &states)));
        times[4].push(seconds(|| together(&v100_general, &states)));
        times[5].push(seconds(|| batched_one(&kernel, &states)));
    }
    let n = states.len() as Real;
    let [a, b, c, d, e, f] = times.map(summary);
    println!(
        "{} samples, {repeats} repeats, one thread; fastest / median:",
        states.len(),
    );
    let ns = |(fast, med): (Real, Real)| {
        format!(
            "{:>9.1} / {:>9.1} ns per sample",
            fast / n * 1e9,
            med / n * 1e9
        )
    };
    println!("  1 variant, full model       {}", ns(a));
    println!("  1 variant, batched kernel   {}", ns(f));
    println!("  1 variant, payload sweep    {}", ns(b));
    println!("  100 variants, payload sweep {}", ns(c));
    println!("  100 variants, full model    {}", ns(d));
    println!(
        "  100 variants of every shape (rank {}), payload sweep {}",
        v100_general.rank(),
        ns(e)
    );
    let ratio = |x: (Real, Real), y: (Real, Real)| format!("{:.2}x / {:.2}x", x.0 / y.0, x.1 / y.1);
    println!(
        "100 variants (sweep) / 1 variant (full model): {}",
        ratio(c, a)
    );
    println!(
        "100 variants (sweep) / 1 variant (sweep):      {}",
        ratio(c, b)
    );
    println!(
        "100 variants (sweep) / 1 variant (batched kernel): {}",
        ratio(c, f)
    );
    println!(
        "100 variants of every shape (sweep) / 1 variant (batched kernel): {}",
        ratio(e, f)
    );
    println!(
        "100 variants: full model / sweep:              {}",
        ratio(d, c)
    );
    println!(
        "100 variants of every shape (sweep) / 1 variant (full model): {}",
        ratio(e, a)
    );
    println!("(the 100 variants of one shape span rank {})", v100.rank());
    Ok(())
}
