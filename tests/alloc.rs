//! The per-sample kernel allocates nothing: a counting global allocator
//! (per thread, so that other tests running meanwhile do not count).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use pardyn::dynamics::{inverse_dynamics_with, Workspace};
use pardyn::math::Vec3;
use pardyn::{Robot, State};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|a| a.get())
}

#[test]
fn the_inverse_dynamics_kernel_allocates_nothing_per_sample() {
    for file in ["seed.toml", "rus.toml", "pus.toml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("workloads/robots")
            .join(file);
        let robot = Robot::from_file(&path).expect("robot");
        let home = robot.home.expect("home");
        let mut ws = Workspace::default();
        let before = allocations();
        let mut sum = 0.0;
        for k in 0..1000 {
            let f = k as f64 / 1000.0;
            let mut s = State::at_rest(
                Vec3::new(home[0] + 0.01 * f, home[1] - 0.01 * f, home[2]),
                Vec3::new(0.02 * f, 0.0, -0.02 * f),
            );
            s.velocity = Vec3::new(0.1, -0.05, 0.02);
            s.angular_acceleration = Vec3::new(0.5, 0.2, -0.3);
            let out = inverse_dynamics_with(&robot, &mut ws, &s);
            assert_eq!(out.status, pardyn::Status::Ok, "{file}");
            sum += out.tau[0];
        }
        assert!(sum.is_finite());
        assert_eq!(
            allocations() - before,
            0,
            "{file}: allocations in 1000 samples"
        );
    }
}

#[test]
fn the_counter_counts() {
    let before = allocations();
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    assert_eq!(v.len(), 3);
    assert!(allocations() > before);
}

/// States near the industrial hexapod's home, moving.
fn industrial_states() -> (Robot, Vec<State>) {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/robots/industrial.toml");
    let robot = Robot::from_file(&path).expect("robot");
    let payload = pardyn::model::RigidBody {
        mass: 500.0,
        com: Vec3::new(0.0, 0.0, 0.3),
        inertia: pardyn::math::Mat3::identity() * 40.0,
    };
    let states = (0..1000)
        .map(|k| {
            let f = k as f64 / 1000.0;
            let mut s = State::at_rest(
                Vec3::new(0.05 * f, -0.05 * f, 1.2),
                Vec3::new(0.02 * f, 0.0, 0.0),
            );
            s.velocity = Vec3::new(0.1, -0.05, 0.02);
            s.acceleration = Vec3::new(1.0, 0.5, 2.0);
            s.angular_acceleration = Vec3::new(0.5, 0.2, -0.3);
            s
        })
        .collect();
    (robot.with_payload(Some(payload)), states)
}

#[test]
fn capacities_and_payload_sweeps_allocate_nothing_per_sample() {
    use pardyn::dynamics::capacity::CapacityModel;
    use pardyn::exec::payload_sweep::{PayloadVariants, VariantEnvelopes};
    let (robot, states) = industrial_states();
    let model = CapacityModel::new(&robot);
    let variants = PayloadVariants::new(&robot, &[robot.payload, None, robot.payload]);
    let mut acc = VariantEnvelopes::new(variants.len());
    let mut ws = Workspace::default();
    let before = allocations();
    let mut sum = 0.0;
    for (k, s) in states.iter().enumerate() {
        let c = model.evaluate(&mut ws, s);
        assert_eq!(c.status, pardyn::Status::Ok);
        sum += c.payload.value().unwrap_or(0.0);
        acc.add(&variants, &mut ws, k as u64, s);
    }
    assert!(sum > 0.0);
    assert_eq!(allocations() - before, 0, "allocations in 1000 samples");
    // By columns, in pieces that split the sweep's blocks.
    let columns: Vec<Vec<f64>> = (0..18)
        .map(|c| states.iter().map(|s| s.to_array()[c]).collect())
        .collect();
    let before = allocations();
    for start in (0..states.len()).step_by(100) {
        let piece = std::array::from_fn(|c| &columns[c][start..start + 100]);
        acc.add_columns(&variants, &mut ws, start as u64, piece);
    }
    assert_eq!(
        allocations() - before,
        0,
        "allocations in 1000 samples by columns"
    );
}
