//! `pardyn design`: a design study (a robot family's variants, each on the
//! workload's duty) into `designs.parquet`, a table of the best ten and a
//! plot of the Pareto front; sharded over the variants. `pardyn family`:
//! one member's robot file.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use arrow::array::{Array, BooleanArray, Float64Array, StringArray, UInt32Array};
use arrow::record_batch::RecordBatch;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use pardyn::design::study::parameters_with;
use pardyn::design::{Family, Study};
use pardyn::exec::RunOptions as ExecOptions;
use pardyn::io::{write_batch, TableFiles};
use pardyn::math::Real;
use pardyn::output::{design_provenance, designs_batch, rank_designs, typed_column};
use pardyn::scale::designs::{evaluate_variants, read_study_segments, run_study_shard};
use pardyn::scale::shard::Shard;

use super::{thread_pool, RunOptions};

/// Arguments of `pardyn design`.
#[derive(clap::Args, Debug)]
pub struct DesignArgs {
    /// Design workload (TOML): a workload with a [design] table naming a
    /// robot family and the ranges of its parameters (docs/design.md).
    study: PathBuf,
    /// Output folder [default: results/<workload name>/].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Compute shard K of N of the variants (K from 0 to N-1) into
    /// OUT/designs/shard=K/; a rerun resumes. Without it, a Slurm job
    /// array's SLURM_ARRAY_TASK_ID/COUNT or a Kubernetes Indexed Job's
    /// JOB_COMPLETION_INDEX (with --shards) name it.
    #[arg(long, value_name = "K/N", conflicts_with = "merge")]
    shard: Option<Shard>,
    /// The number of shards N, for JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "N", conflicts_with_all = ["shard", "merge"], value_parser = clap::value_parser!(u64).range(1..))]
    shards: Option<u64>,
    /// Combine the shards' segments in OUT into designs.parquet (the same
    /// file an unsharded run writes), with the table, plot and robots.
    #[arg(long)]
    merge: bool,
    /// Write the robot files of the K best feasible variants into
    /// OUT/robots/ (e.g. `best:5`).
    #[arg(long, value_name = "best:K", value_parser = parse_best)]
    write_robots: Option<usize>,
    /// Write no plot.
    #[arg(long)]
    no_plots: bool,
    #[command(flatten)]
    run: RunOptions,
}

fn parse_best(text: &str) -> Result<usize, String> {
    text.strip_prefix("best:")
        .and_then(|k| k.parse::<usize>().ok())
        .filter(|k| *k > 0)
        .ok_or_else(|| format!("expected best:K with K >= 1, found `{text}`"))
}

/// Arguments of `pardyn family`.
#[derive(clap::Args, Debug)]
pub struct FamilyArgs {
    /// Family file (TOML, docs/design.md).
    family: PathBuf,
    /// Parameters that differ from the family's [parameters], as
    /// name=value pairs separated by commas (e.g.
    /// `base_radius=0.55,home_height=0.5`).
    #[arg(long, value_name = "NAME=VALUE,...", default_value = "")]
    set: String,
    /// The robot's name [default: <family name>-custom].
    #[arg(long)]
    name: Option<String>,
    /// Write the robot file here instead of printing it.
    #[arg(long, short)]
    out: Option<PathBuf>,
}

/// `pardyn family`.
pub fn family(args: FamilyArgs) -> anyhow::Result<ExitCode> {
    let family = Family::from_file(&args.family)?;
    let values = parameters_with(&family, &args.set).map_err(|e| anyhow::anyhow!("--set: {e}"))?;
    let name = args
        .name
        .unwrap_or_else(|| format!("{}-custom", family.name));
    let text = family.robot_toml(&values, &name)?;
    // The member must be a valid robot: say so here, not when it is used.
    pardyn::Robot::from_toml_str(&text, &args.family)
        .context("the family's member is not a valid robot")?;
    match args.out {
        Some(path) => {
            write_text(&path, &text)?;
            eprintln!("wrote {}", path.display());
        }
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}

/// `pardyn design`.
pub fn run(args: DesignArgs) -> anyhow::Result<ExitCode> {
    let study = Study::from_file(&args.study)?;
    // The duty must be valid on the nominal member before any variant runs,
    // so that a mistake in it is an error, not every variant infeasible.
    study
        .nominal_workload(&TableFiles)
        .with_context(|| format!("the duty of {}", args.study.display()))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&study.name));
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    let options = ExecOptions {
        out_dir: out.clone(),
        chunk: args.run.chunk as usize,
        samples: false,
        workspace: false,
        simulations: false,
        stop: Some(super::run::stop_on_ctrl_c()),
    };
    let pool = thread_pool(args.run.threads)?;
    let shard = match args.shard {
        Some(s) => Some(s),
        None if args.merge => None,
        None => Shard::from_env(|k| std::env::var(k).ok(), args.shards)
            .context("cannot tell which shard to run")?,
    };
    let batches = if let Some(shard) = shard {
        let owned = pardyn::scale::designs::shard_variants(shard, study.variants.len());
        let bar = variant_bar(owned.len() as u64, args.run.quiet);
        let (computed, total) = pool
            .install(|| run_study_shard(&study, shard, &out, &TableFiles, &options, &|| bar.inc(1)))
            .with_context(|| format!("running shard {shard} of {}", args.study.display()))?;
        bar.finish_and_clear();
        if !args.run.quiet {
            eprintln!(
                "shard {shard}: variants {}..{} done ({computed} computed now, {} kept); \
                 combine the shards with `pardyn design {} --merge --out {}`",
                owned.start,
                owned.end,
                total - computed,
                args.study.display(),
                out.display()
            );
        }
        return Ok(ExitCode::SUCCESS);
    } else if args.merge {
        read_study_segments(&study, &out)?
    } else {
        let bar = variant_bar(study.variants.len() as u64, args.run.quiet);
        let results = pool
            .install(|| {
                evaluate_variants(
                    &study,
                    0..study.variants.len(),
                    &TableFiles,
                    &options,
                    &|| bar.inc(1),
                )
            })
            .with_context(|| format!("running {}", args.study.display()))?;
        bar.finish_and_clear();
        vec![designs_batch(study.family.kind, &results)?]
    };
    let ranked = rank_designs(study.family.kind, &batches)?;
    let path = out.join("designs.parquet");
    write_batch(&path, &ranked, &design_provenance(&study))
        .with_context(|| format!("writing {}", path.display()))?;
    let mut written = vec![path];
    if !args.no_plots {
        written.extend(pardyn::plot::design_plot(&out, &study.name, &ranked)?);
    }
    if let Some(k) = args.write_robots {
        written.extend(write_best_robots(&study, &ranked, k, &out.join("robots"))?);
    }
    if !args.run.quiet {
        print_best(&study, &ranked);
        for f in &written {
            println!("wrote {}", f.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn variant_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} variants ({per_sec}, ETA {eta})",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

/// Row indices of the feasible variants by rank.
fn by_rank(ranked: &RecordBatch) -> Vec<usize> {
    let Some(rank) = typed_column::<UInt32Array>(ranked, "rank") else {
        return Vec::new();
    };
    let mut rows: Vec<usize> = (0..ranked.num_rows())
        .filter(|&r| rank.is_valid(r))
        .collect();
    rows.sort_by_key(|&r| rank.value(r));
    rows
}

fn write_best_robots(
    study: &Study,
    ranked: &RecordBatch,
    k: usize,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the folder {}", dir.display()))?;
    let variant = typed_column::<UInt32Array>(ranked, "variant")
        .context("designs table without a variant column")?;
    let mut files = Vec::new();
    for r in by_rank(ranked).into_iter().take(k) {
        let v = variant.value(r) as usize;
        let path = dir.join(format!("{}.toml", study.member_name(v)));
        write_text(&path, &study.robot_toml(v)?)?;
        files.push(path);
    }
    Ok(files)
}

/// Writes `text` under a temporary name, then renames it into place.
fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().to_string());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot rename into {}", path.display()))
}

/// The terminal table of the ten best feasible variants.
fn print_best(study: &Study, ranked: &RecordBatch) {
    let f64s = |n: &str| typed_column::<Float64Array>(ranked, n);
    let text = |n: &str| typed_column::<StringArray>(ranked, n);
    let feasible = typed_column::<BooleanArray>(ranked, "feasible").map_or(0, |a| a.true_count());
    println!(
        "{}: {} variants of `{}`, {feasible} feasible",
        study.name,
        study.variants.len(),
        study.family.name
    );
    let rows = by_rank(ranked);
    if rows.is_empty() {
        if let Some(reason) = text("reason") {
            let mut counts = std::collections::BTreeMap::<String, usize>::new();
            for r in 0..reason.len() {
                if reason.is_valid(r) {
                    let why = reason.value(r);
                    let head = why.split(':').next().unwrap_or(why).to_string();
                    *counts.entry(head).or_default() += 1;
                }
            }
            for (why, n) in counts {
                println!("  {n} infeasible: {why}");
            }
        }
        return;
    }
    let names = study.family.kind.parameters();
    let varied: Vec<&str> = study.varied.iter().map(|&k| names[k]).collect();
    let mut header = format!("{:>4} {:>7}", "rank", "variant");
    for name in &varied {
        header.push_str(&format!(" {name:>16}"));
    }
    header.push_str(&format!(
        " {:>13} {:>12} {:>9} {:>7} {:<12}",
        "peak_force", "stroke_used", "condition", "pareto", "drive"
    ));
    println!("{header}");
    let variant = typed_column::<UInt32Array>(ranked, "variant");
    let pareto = typed_column::<BooleanArray>(ranked, "pareto");
    let varied_columns: Vec<Option<&Float64Array>> = varied.iter().map(|n| f64s(n)).collect();
    let value = |a: Option<&Float64Array>, r: usize| {
        a.filter(|a| a.is_valid(r))
            .map_or(Real::NAN, |a| a.value(r))
    };
    let actuator = study.family.kind.actuator();
    let (effort, position) = (actuator.effort_unit(), actuator.position_unit());
    let (peak, stroke, condition, drive) = (
        f64s("peak_force"),
        f64s("stroke_used"),
        f64s("worst_condition"),
        text("drive"),
    );
    for (k, &r) in rows.iter().take(10).enumerate() {
        let mut line = format!("{:>4} {:>7}", k + 1, variant.map_or(0, |a| a.value(r)));
        for column in &varied_columns {
            line.push_str(&format!(" {:>16.6}", value(*column, r)));
        }
        line.push_str(&format!(
            " {:>13} {:>12} {:>9.3} {:>7} {:<12}",
            format!("{:.4} {effort}", value(peak, r)),
            format!("{:.4} {position}", value(stroke, r)),
            value(condition, r),
            if pareto.is_some_and(|a| a.value(r)) {
                "yes"
            } else {
                ""
            },
            drive.filter(|a| a.is_valid(r)).map_or("", |a| a.value(r))
        ));
        println!("{line}");
    }
}
