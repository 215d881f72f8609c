//! `pardyn bench`: throughput of the inverse-dynamics kernel on one robot,
//! in nanoseconds per sample:
//!
//! - `reference`: one thread, a plain loop of `inverse_dynamics_with` (the
//!   nalgebra path that the tests hold to the oracle);
//! - `scalar`: one thread, the batched kernel's one-lane instantiation;
//! - `batched (1 thread)`: the batched kernel with the widest lanes here,
//!   without the condition number column (`Condition::Omitted`, as
//!   `pardyn inverse` runs it; the statuses are the same);
//! - `batched`: the same across the thread pool, each thread
//!   reusing its buffers, wall time per sample (for robots without a
//!   batched form, `exec::inverse_columns`);
//! - `sweep`: an envelope-only workspace sweep end to end through
//!   `pipeline::run_workload` (what `pardyn run` runs), `envelopes.parquet`
//!   written to a temporary folder that is removed afterwards;
//! - `payload variants`: one thread, [`PAYLOAD_VARIANTS`] payloads of one
//!   shape (the robot's `[payload]`, or a block on the platform) through
//!   the payload sweep (`exec::payload_sweep`) into their envelopes, per
//!   sample for all of them; fed by columns, a chunk at a time, as the
//!   kernel is.
//!
//! - `leg kinds`: one thread, the batched kernel on the shipped robot of
//!   each leg kind (`workloads/robots/seed.toml`, `rus.toml`, `pus.toml`,
//!   compiled in), on random states around their homes: the kinds'
//!   costs side by side, timed in the same run.
//!
//! The JSON also names the robot's `leg_kind` (`ups`, `rus`, `pus` or
//! `mixed`), so that runs on robots of each kind can be told apart.
//!
//! Robots with fewer than six degrees of freedom have no batched kernel:
//! their `scalar` and `batched (1 thread)` figures are the reference
//! path's.
//!
//! The samples are random states around the robot's `home`, generated
//! before any timing into 18 columns, so that the loops stream distinct
//! samples from memory. Each figure is the median of `--rounds` timings
//! of it, one after the other.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context;

use pardyn::dynamics::{inverse_dynamics_with, Workspace};
use pardyn::exec::{self, StateColumns};
use pardyn::kernel::{Condition, KernelModel, KernelOutput};
use pardyn::lanes::Isa;
use pardyn::math::Vec6;
use pardyn::model::Dof;
use pardyn::pipeline;
use pardyn::state::Status;
use pardyn::workload::Workload;
use pardyn::Robot;

use super::{load_robot, thread_pool};

/// Arguments of `pardyn bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Robot file (TOML); it must have a `home` pose.
    #[arg(long, short)]
    robot: PathBuf,
    /// Random states to time (and about as many grid poses for the sweep).
    #[arg(long, short = 'n', default_value_t = 1_000_000, value_parser = clap::value_parser!(u64).range(1..))]
    samples: u64,
    /// Worker threads of the batched and sweep measurements (0: one per
    /// core); the scalar one always runs on one thread.
    #[arg(long, short = 'j', default_value_t = 0)]
    threads: usize,
    /// Times each figure this many times and reports the median (the
    /// machine's noise shows in the spread between runs of one round).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    rounds: u64,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    json: bool,
}

/// Half-width of the random poses around home: position (m).
const POSITION: f64 = 0.02;
/// Half-width of the random poses around home: angles (rad), 2 degrees.
const ANGLE: f64 = 2.0 * std::f64::consts::PI / 180.0;
/// Largest velocity component (m/s) and angular velocity component (rad/s).
const VELOCITY: [f64; 2] = [0.1, 0.2];
/// Largest acceleration component (m/s^2) and angular one (rad/s^2).
const ACCELERATION: [f64; 2] = [1.0, 2.0];
/// Half-width in x and y of the sweep's grid around home (m).
const SWEEP_HALF_WIDTH: f64 = 0.01;

/// Payload variants of the `payload variants` figure.
const PAYLOAD_VARIANTS: usize = 100;

/// The shipped robot of each leg kind, for the `leg kinds` figures.
const LEG_KIND_ROBOTS: [(&str, &str, &str); 3] = [
    (
        "ups",
        "workloads/robots/seed.toml",
        include_str!("../../workloads/robots/seed.toml"),
    ),
    (
        "rus",
        "workloads/robots/rus.toml",
        include_str!("../../workloads/robots/rus.toml"),
    ),
    (
        "pus",
        "workloads/robots/pus.toml",
        include_str!("../../workloads/robots/pus.toml"),
    ),
];

/// At most this many states for each of the `leg kinds` figures.
const LEG_KIND_SAMPLES: usize = 1 << 18;

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny deterministic generator,
/// so that the command needs no random-number dependency.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform on `[-1, 1)`.
    fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
    }
}

/// `n` random states around `home`, as the 18 state columns: pose within
/// ±2 cm and ±2° of home, each velocity component up to 0.1 m/s or
/// 0.2 rad/s, each acceleration component up to 1 m/s^2 or 2 rad/s^2; for
/// a robot with fewer than six degrees of freedom, projected onto them.
fn random_states(home: &[f64; 6], n: usize, dof: &Dof) -> [Vec<f64>; 18] {
    let mut rng = SplitMix64(1);
    let mut columns: [Vec<f64>; 18] = std::array::from_fn(|_| Vec::with_capacity(n));
    for _ in 0..n {
        let mut state = [0.0; 18];
        for (k, value) in state.iter_mut().enumerate() {
            let angular = (k / 3) % 2;
            *value = match k / 6 {
                0 => home[k] + rng.symmetric() * [POSITION, ANGLE][angular],
                1 => rng.symmetric() * VELOCITY[angular],
                _ => rng.symmetric() * ACCELERATION[angular],
            };
        }
        if !dof.is_full() {
            for k in (0..6).filter(|&k| !dof.is_free(k)) {
                state[k] = home[k];
            }
            for first in [6, 12] {
                let v = Vec6::from_column_slice(&state[first..first + 6]);
                state[first..first + 6].copy_from_slice(dof.expand(&dof.reduce(&v)).as_slice());
            }
        }
        for (column, value) in columns.iter_mut().zip(state) {
            column.push(value);
        }
    }
    columns
}

/// One thread, the batched kernel with `isa` over every sample, in
/// chunks of the engine's size so that outputs stay in cache as they do
/// in a run.
fn time_kernel(model: &KernelModel, isa: Isa, columns: &[Vec<f64>; 18]) -> Duration {
    let mut out = KernelOutput::default();
    let n = columns[0].len();
    let mut sum = 0.0;
    let start = Instant::now();
    let mut row = 0;
    while row < n {
        let end = (row + exec::DEFAULT_CHUNK).min(n);
        let chunk: [&[f64]; 18] = std::array::from_fn(|c| &columns[c][row..end]);
        model.inverse_with(isa, chunk, Condition::Omitted, &mut out);
        sum += out.tau[0][0];
        row = end;
    }
    let elapsed = start.elapsed();
    std::hint::black_box(sum);
    elapsed
}

/// One thread, the batched kernel with `isa` on each shipped robot of
/// [`LEG_KIND_ROBOTS`], `n` random states around its home: ns per sample,
/// the median of `rounds`.
fn time_leg_kinds(isa: Isa, n: usize, rounds: u64) -> anyhow::Result<[f64; 3]> {
    let mut figures = [0.0; 3];
    for (figure, (kind, path, text)) in figures.iter_mut().zip(LEG_KIND_ROBOTS) {
        let robot = Robot::from_toml_str(text, Path::new(path))
            .with_context(|| format!("the shipped {kind} robot {path} (a pardyn bug)"))?;
        let (Some(home), Some(model)) = (robot.home, KernelModel::new(&robot)) else {
            anyhow::bail!(
                "the shipped {kind} robot {path} has no home or no batched form (a pardyn bug)"
            );
        };
        let columns = random_states(&home, n, &robot.dof);
        let elapsed = median(rounds, || time_kernel(&model, isa, &columns));
        *figure = ns_per_sample(elapsed, n as u64);
    }
    Ok(figures)
}

/// The batched kernel across the pool's threads, chunk by chunk, each
/// thread reusing its output buffers: the kernel's own throughput, without
/// the allocation of result columns that `exec::inverse_columns` adds.
fn time_kernel_parallel(model: &KernelModel, isa: Isa, columns: &[Vec<f64>; 18]) -> Duration {
    use rayon::prelude::*;
    let n = columns[0].len();
    let start = Instant::now();
    let sum: f64 = (0..n.div_ceil(exec::DEFAULT_CHUNK))
        .into_par_iter()
        .map_init(KernelOutput::default, |out, c| {
            let rows = c * exec::DEFAULT_CHUNK..((c + 1) * exec::DEFAULT_CHUNK).min(n);
            let chunk: [&[f64]; 18] = std::array::from_fn(|k| &columns[k][rows.clone()]);
            model.inverse_with(isa, chunk, Condition::Omitted, out);
            out.tau[0][0]
        })
        .sum();
    let elapsed = start.elapsed();
    std::hint::black_box(sum);
    elapsed
}

/// One thread: [`PAYLOAD_VARIANTS`] payloads of one shape, 10 kg to
/// 1000 kg, over every sample through the payload sweep.
fn time_payload_variants(robot: &Robot, states: StateColumns<'_>) -> Duration {
    use pardyn::exec::payload_sweep::{PayloadVariants, VariantEnvelopes};
    use pardyn::math::{Mat3, Vec3};
    use pardyn::model::RigidBody;
    let shape = robot.payload.unwrap_or(RigidBody {
        mass: 1.0,
        com: Vec3::new(0.0, 0.0, 0.1),
        inertia: Mat3::identity() * 0.01,
    });
    let payloads: Vec<Option<RigidBody>> = (0..PAYLOAD_VARIANTS)
        .map(|k| {
            let mass = 10.0 + 990.0 * k as f64 / (PAYLOAD_VARIANTS - 1) as f64;
            Some(RigidBody {
                mass,
                com: shape.com,
                inertia: shape.inertia * (mass / shape.mass),
            })
        })
        .collect();
    let variants = PayloadVariants::new(robot, &payloads);
    let mut ws = Workspace::default();
    let start = Instant::now();
    let mut acc = VariantEnvelopes::new(variants.len());
    // By columns, a chunk at a time, as the kernel's figures read them.
    let columns = states.columns();
    let n = states.len();
    for row in (0..n).step_by(exec::DEFAULT_CHUNK) {
        let end = (row + exec::DEFAULT_CHUNK).min(n);
        let chunk = columns.map(|c| &c[row..end]);
        acc.add_columns(&variants, &mut ws, row as u64, chunk);
    }
    let first = acc.envelope(&variants, 0, |_| pardyn::envelope::Place {
        t: f64::NAN,
        pose: [0.0; 6],
    });
    let elapsed = start.elapsed();
    std::hint::black_box(first);
    elapsed
}

/// The robot's leg kind for the JSON: one name, or `mixed`.
fn leg_kind(robot: &Robot) -> &'static str {
    use pardyn::model::LegKind;
    let name = |k: &LegKind| match k {
        LegKind::Ups { .. } => "ups",
        LegKind::Rus { .. } => "rus",
        LegKind::Pus { .. } => "pus",
    };
    let first = name(&robot.legs[0].kind);
    if robot.legs.iter().all(|l| name(&l.kind) == first) {
        first
    } else {
        "mixed"
    }
}

/// One thread, one sample after the other: time and samples not `ok`.
fn time_reference(robot: &Robot, states: StateColumns<'_>) -> (Duration, usize) {
    let mut ws = Workspace::default();
    let mut sum = 0.0;
    let mut failed = 0;
    let start = Instant::now();
    for row in 0..states.len() {
        let out = inverse_dynamics_with(robot, &mut ws, &states.state(row));
        if out.status == Status::Ok {
            sum += out.tau.iter().sum::<f64>();
        } else {
            failed += 1;
        }
    }
    let elapsed = start.elapsed();
    std::hint::black_box(sum);
    (elapsed, failed)
}

/// A folder under the system's temporary folder, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> anyhow::Result<Self> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let path =
            std::env::temp_dir().join(format!("pardyn-bench-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&path)
            .with_context(|| format!("cannot create the temporary folder {}", path.display()))?;
        Ok(Self(path))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `text` as a TOML basic string.
fn toml_string(text: &str) -> String {
    format!("\"{}\"", text.replace('\\', "\\\\").replace('"', "\\\""))
}

/// Grid steps in x and y whose product is close to `n` (at least `n`).
fn grid_steps(n: u64) -> (u64, u64) {
    let nx = (n as f64).sqrt().ceil().max(1.0) as u64;
    (nx, n.div_ceil(nx))
}

/// The text of an envelope-only workload: one sweep of about `n` poses in
/// x and y around home (those of them that are free), one `motion` load
/// (within the robot's degrees of freedom).
fn sweep_workload(robot_path: &Path, home: &[f64; 6], n: u64, dof: &Dof) -> String {
    let (nx, ny) = grid_steps(n);
    let within = |v: [f64; 6]| -> Vec<f64> {
        dof.expand(&dof.reduce(&Vec6::from(v)))
            .iter()
            .copied()
            .collect()
    };
    let axis = |centre: f64, steps: u64| {
        if steps == 1 {
            format!("{centre:?}")
        } else {
            format!(
                "[{:?}, {:?}, {steps}]",
                centre - SWEEP_HALF_WIDTH,
                centre + SWEEP_HALF_WIDTH
            )
        }
    };
    format!(
        "name = \"bench\"\n\
         robot = {robot}\n\
         \n\
         [[workspaces]]\n\
         name = \"around-home\"\n\
         x = {x}\n\
         y = {y}\n\
         \n\
         [[workspaces.loads]]\n\
         name = \"motion\"\n\
         kind = \"motion\"\n\
         twist = {twist:?}\n\
         acceleration = {acceleration:?}\n",
        robot = toml_string(&robot_path.display().to_string()),
        x = axis(home[0], if dof.is_free(0) { nx } else { 1 }),
        y = axis(home[1], if dof.is_free(1) { ny } else { 1 }),
        twist = within([0.05, 0.05, 0.0, 0.0, 0.0, 0.1]),
        acceleration = within([0.5, 0.5, 0.0, 0.0, 0.0, 1.0]),
    )
}

/// Times the sweep end to end inside `pool`, `rounds` times: the median
/// time and the grid poses.
fn time_sweep(
    pool: &rayon::ThreadPool,
    robot_path: &Path,
    home: &[f64; 6],
    n: u64,
    dof: &Dof,
    rounds: u64,
) -> anyhow::Result<(Duration, u64)> {
    let absolute = std::fs::canonicalize(robot_path)
        .with_context(|| format!("cannot resolve the robot file {}", robot_path.display()))?;
    let dir = TempDir::new()?;
    let path = dir.0.join("bench.toml");
    let text = sweep_workload(&absolute, home, n, dof);
    std::fs::write(&path, &text)
        .with_context(|| format!("cannot write the sweep's workload {}", path.display()))?;
    let workload = Workload::from_toml_str(&text, &path, &pardyn::io::TableFiles)
        .context("building the sweep's workload (a pardyn bug)")?;
    let poses = pardyn::plan::Plan::new(&workload).total_samples;
    let options = exec::RunOptions {
        out_dir: dir.0.join("out"),
        chunk: exec::DEFAULT_CHUNK,
        samples: false,
        workspace: false,
        simulations: false,
        stop: None,
    };
    let mut times = Vec::new();
    for _ in 0..rounds.max(1) {
        let start = Instant::now();
        let summary = pool
            .install(|| pipeline::run_workload(&workload, &options, &|_| {}))
            .context("running the workspace sweep")?;
        times.push(start.elapsed());
        std::hint::black_box(&summary.envelopes);
    }
    let elapsed = median_of(times);
    Ok((elapsed, poses))
}

/// The median of `rounds` timings by `time`.
fn median(rounds: u64, mut time: impl FnMut() -> Duration) -> Duration {
    median_of((0..rounds.max(1)).map(|_| time()).collect())
}

/// The median of `times` (the upper of the middle two for an even count;
/// zero for none).
fn median_of(mut times: Vec<Duration>) -> Duration {
    times.sort_unstable();
    times.get(times.len() / 2).copied().unwrap_or_default()
}

fn ns_per_sample(elapsed: Duration, samples: u64) -> f64 {
    elapsed.as_secs_f64() * 1e9 / samples as f64
}

/// `pardyn bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    let loaded = load_robot(&args.robot)?;
    let robot = &loaded.robot;
    let Some(home) = robot.home else {
        anyhow::bail!(
            "{}: the robot file has no `home` pose; pardyn bench samples states around it \
             (add home = [x, y, z, roll, pitch, yaw] at the top level)",
            args.robot.display()
        );
    };
    let n = usize::try_from(args.samples).context("--samples is too large for this machine")?;
    let columns = random_states(&home, n, &robot.dof);
    let states = StateColumns::new(columns.each_ref().map(Vec::as_slice))
        .context("state columns of unequal length")?;
    let pool = thread_pool(args.threads)?;
    let threads = pool.current_num_threads();
    let threads_text = match threads {
        1 => "1 thread".to_string(),
        t => format!("{t} threads"),
    };

    let rounds = args.rounds;
    let mut failed = 0;
    let reference = median(rounds, || {
        let (elapsed, not_ok) = time_reference(robot, states);
        failed = not_ok;
        elapsed
    });
    let model = KernelModel::new(robot);
    let isa = Isa::detect();
    let (scalar, lanes) = match &model {
        Some(m) => (
            median(rounds, || time_kernel(m, Isa::Scalar, &columns)),
            median(rounds, || time_kernel(m, isa, &columns)),
        ),
        None => (reference, reference),
    };

    let batched = median(rounds, || match &model {
        Some(m) => pool.install(|| time_kernel_parallel(m, isa, &columns)),
        None => {
            let start = Instant::now();
            let results =
                pool.install(|| exec::inverse_columns(robot, states, exec::DEFAULT_CHUNK, &|_| {}));
            std::hint::black_box(&results);
            start.elapsed()
        }
    });

    let (sweep, poses) = time_sweep(&pool, &args.robot, &home, args.samples, &robot.dof, rounds)?;
    let variants = median(rounds, || time_payload_variants(robot, states));
    let kinds = time_leg_kinds(isa, n.min(LEG_KIND_SAMPLES), rounds)?;

    let figures = [
        ns_per_sample(reference, args.samples),
        ns_per_sample(scalar, args.samples),
        ns_per_sample(lanes, args.samples),
        ns_per_sample(batched, args.samples),
        ns_per_sample(sweep, poses),
        ns_per_sample(variants, args.samples),
    ];
    let isa_name = if model.is_some() {
        isa.name()
    } else {
        "none (fewer than six degrees of freedom)"
    };
    let operations = model.as_ref().map(|m| {
        let first: [f64; 18] = std::array::from_fn(|c| columns[c][0]);
        m.operation_count_with(&first, Condition::Omitted).1
    });
    let flops = operations.map_or("null".to_string(), |o| o.flops().to_string());
    if failed > 0 {
        eprintln!(
            "warning: {failed} of {n} random states around home were not computed (not ok); \
             the figures include them"
        );
    }
    if args.json {
        println!(
            "{{\"samples\": {}, \"threads\": {threads}, \"isa\": \"{isa_name}\", \
             \"reference_ns_per_sample\": {:.3}, \"scalar_ns_per_sample\": {:.3}, \
             \"batched_one_thread_ns_per_sample\": {:.3}, \"batched_ns_per_sample\": {:.3}, \
             \"sweep_ns_per_sample\": {:.3}, \"flops_per_sample\": {flops}, \
             \"leg_kind\": \"{}\", \"payload_variants\": {PAYLOAD_VARIANTS}, \
             \"payload_variants_ns_per_sample\": {:.3}, \
             \"batched_one_thread_ns_per_sample_ups\": {:.3}, \
             \"batched_one_thread_ns_per_sample_rus\": {:.3}, \
             \"batched_one_thread_ns_per_sample_pus\": {:.3}, \"rounds\": {rounds}}}",
            args.samples,
            figures[0],
            figures[1],
            figures[2],
            figures[3],
            figures[4],
            leg_kind(robot),
            figures[5],
            kinds[0],
            kinds[1],
            kinds[2]
        );
    } else {
        println!(
            "pardyn bench: {} ({}), {} random states around home, {threads_text}, \
             median of {rounds} rounds",
            robot.name,
            args.robot.display(),
            args.samples
        );
        let rows = [
            "reference (1 thread, inverse_dynamics_with)".to_string(),
            "scalar    (1 thread, batched kernel, 1 lane)".to_string(),
            format!("batched   (1 thread, {isa_name})"),
            format!("batched   ({threads_text}, {isa_name})"),
            format!("sweep     ({threads_text}, run_workload, {poses} grid poses)"),
            format!("payload variants (1 thread, {PAYLOAD_VARIANTS} of one shape, per sample)"),
        ];
        let width = rows.iter().map(String::len).max().unwrap_or(0);
        println!("{:width$}  {:>10}  {:>12}", "", "ns/sample", "samples/s");
        for (row, ns) in rows.iter().zip(figures) {
            println!("{row:width$}  {ns:>10.1}  {:>10.3} M", 1e3 / ns);
        }
        println!(
            "leg kinds, batched (1 thread, {}, the shipped robot of each kind):",
            isa.name()
        );
        for ((kind, path, _), ns) in LEG_KIND_ROBOTS.iter().zip(kinds) {
            let row = format!("  6-{} ({path})", kind.to_uppercase());
            println!("{row:width$}  {ns:>10.1}  {:>10.3} M", 1e3 / ns);
        }
        if let Some(o) = operations {
            println!(
                "batched kernel, one sample: {} flops ({} add, {} mul, {} fma, {} div, {} sqrt; \
                 {} compares, selects and sign operations)",
                o.flops(),
                o.add,
                o.mul,
                o.fma,
                o.div,
                o.sqrt,
                o.other
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
