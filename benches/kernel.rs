//! Criterion benchmarks of the inverse-dynamics kernel on the seed 6-UPS:
//! the reference path on one sample; the batched kernel on 1,024 distinct
//! samples with each instruction set this processor runs, one thread (the
//! figure the performance targets are about); a batch of 10^5 samples
//! through `exec::inverse_columns` on one thread and on all threads.
//! Inputs are made before timing.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use pardyn::exec::{inverse_columns, StateColumns};
use pardyn::{inverse_dynamics, Robot, State};

fn seed_robot() -> Robot {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/workloads/robots/seed.toml");
    Robot::from_file(std::path::Path::new(path)).expect("the shipped seed robot is valid")
}

/// Random states around the seed robot's home: +-5 cm, +-5 deg, moderate
/// twists and accelerations.
fn random_states(n: usize) -> [Vec<f64>; 18] {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let home = [0.0, 0.0, 0.533, 0.0, 0.0, 0.0];
    let spread = [0.05, 0.05, 0.05, 0.087, 0.087, 0.087];
    let mut columns: [Vec<f64>; 18] = std::array::from_fn(|_| Vec::with_capacity(n));
    for _ in 0..n {
        for (k, column) in columns.iter_mut().enumerate() {
            let x = if k < 6 {
                home[k] + spread[k] * rng.random_range(-1.0..1.0)
            } else {
                rng.random_range(-0.5..0.5)
            };
            column.push(x);
        }
    }
    columns
}

fn kernel(c: &mut Criterion) {
    let robot = seed_robot();
    let columns = random_states(1024);
    let states: Vec<State> = (0..1024)
        .map(|r| State::from_array(&std::array::from_fn(|k| columns[k][r])))
        .collect();
    let mut group = c.benchmark_group("kernel_scalar");
    group.throughput(Throughput::Elements(1));
    let mut r = 0;
    group.bench_function("seed_inverse_1_sample", |b| {
        b.iter(|| {
            r = (r + 1) % states.len();
            inverse_dynamics(&robot, std::hint::black_box(&states[r]))
        })
    });
    group.finish();
}

fn batched_kernel(c: &mut Criterion) {
    use pardyn::kernel::{KernelModel, KernelOutput};
    use pardyn::lanes::Isa;
    let robot = seed_robot();
    let model = KernelModel::new(&robot).expect("the seed robot is 6-UPS");
    let n = 1024;
    let columns = random_states(n);
    let mut group = c.benchmark_group("kernel_batched");
    group.throughput(Throughput::Elements(n as u64));
    for isa in [Isa::Scalar, Isa::Avx2, Isa::Avx512] {
        if !isa.available() {
            continue;
        }
        let mut out = KernelOutput::default();
        group.bench_function(format!("seed_inverse_1024_{}", isa.name()), |b| {
            b.iter(|| {
                model.inverse(isa, columns.each_ref().map(Vec::as_slice), &mut out);
                std::hint::black_box(out.tau[0][0])
            })
        });
    }
    group.finish();
}

fn batch(c: &mut Criterion) {
    let robot = seed_robot();
    let n = 100_000;
    let columns = random_states(n);
    let states = StateColumns::new(columns.each_ref().map(Vec::as_slice)).expect("equal lengths");
    let mut group = c.benchmark_group("batch");
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(10);
    for threads in [1, 0] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let name = format!("seed_inverse_1e5_{}threads", pool.current_num_threads());
        group.bench_function(name, |b| {
            b.iter_batched(
                || (),
                |_| pool.install(|| inverse_columns(&robot, states, 4096, &|_| {})),
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

/// The paper's "m processors": the six legs of one sample split across
/// threads, against the same legs one after the other.
fn per_leg_split(c: &mut Criterion) {
    use pardyn::dynamics::{leg_contribution, project_onto_actuators, LegContribution};
    use pardyn::kinematics::{robot_geometry_into, RobotGeometry};
    use rayon::prelude::*;
    let robot = seed_robot();
    let n = 2000;
    let columns = random_states(n);
    let states: Vec<State> = (0..n)
        .map(|r| State::from_array(&std::array::from_fn(|k| columns[k][r])))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .build()
        .expect("thread pool");
    let mut group = c.benchmark_group("per_leg");
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(10);
    for split in [false, true] {
        let name = if split {
            "legs_across_threads"
        } else {
            "legs_in_sequence"
        };
        group.bench_function(name, |b| {
            let mut g = RobotGeometry::default();
            let mut q = [0.0; 6];
            b.iter(|| {
                pool.install(|| {
                    let mut sum = 0.0;
                    for s in &states {
                        if robot_geometry_into(&robot, s, &mut g, &mut q).is_err() {
                            continue;
                        }
                        let legs: [LegContribution; 6] = if split {
                            let v: Vec<LegContribution> = (0..6)
                                .into_par_iter()
                                .map(|i| leg_contribution(&robot, &g, s, i))
                                .collect();
                            std::array::from_fn(|i| v[i])
                        } else {
                            std::array::from_fn(|i| leg_contribution(&robot, &g, s, i))
                        };
                        sum += project_onto_actuators(&robot, &g, s, &legs).0[0];
                    }
                    sum
                })
            })
        });
    }
    group.finish();
}

// The macro defines an undocumented `pub fn benches`.
#[allow(missing_docs)]
mod group {
    use super::*;
    criterion_group!(benches, kernel, batched_kernel, batch, per_leg_split);
}
use group::benches;
criterion_main!(benches);
