//! `pardyn merge`: the shards of a run combined into the files an
//! unsharded run writes. Envelopes are rebuilt by folding the shards'
//! stripe envelopes in run order, which replays the unsharded reduction
//! addition for addition (see [`crate::exec::stripes`]); workspace and sample
//! rows are concatenated in run order. Every shard must be there once,
//! complete, of the same workload and robot, with its files as written.

use std::path::{Path, PathBuf};

use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::envelope::CaseEnvelope;
use crate::exec::stripes::{stripes_of, CaseTotals, StripeEnvelope, STRIPE_SAMPLES};
use crate::io::{IoError, TableWriter};
use crate::math::LEGS;
use crate::output::{self, OutputError, StripeRow};
use crate::plan::Plan;
use crate::scale::manifest::{file_sha256, Layout, Manifest, ManifestError};
use crate::scale::shard::Shard;
use crate::workload::{Workload, WorkloadError};

/// Why shards cannot be merged.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MergeError {
    /// No manifest at all.
    #[error(
        "{}: no shard manifests (_pardyn/shard=K.toml): is this the --out folder of \
         `pardyn run --shard K/N`?",
        dir.display()
    )]
    NoShards {
        /// The folder.
        dir: PathBuf,
    },
    /// A manifest could not be read.
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    /// Shards missing from the split.
    #[error("{}: shard(s) {} of {count} missing: run them before merging", dir.display(), list(.missing))]
    Missing {
        /// The folder.
        dir: PathBuf,
        /// N.
        count: u64,
        /// The missing K.
        missing: Vec<u64>,
    },
    /// A shard present twice.
    #[error("{}: duplicated shard: {detail}", path.display())]
    Duplicate {
        /// The manifest.
        path: PathBuf,
        /// How.
        detail: String,
    },
    /// A shard of other work.
    #[error("{}: foreign shard: {detail}", path.display())]
    Foreign {
        /// The manifest or file.
        path: PathBuf,
        /// How it differs.
        detail: String,
    },
    /// A shard not finished.
    #[error(
        "{}: shard {shard} is incomplete ({done} of {segments} segments): rerun it \
         (pardyn run ... --shard {shard}/N) and it resumes",
        path.display()
    )]
    Incomplete {
        /// The manifest.
        path: PathBuf,
        /// K.
        shard: u64,
        /// Segments done.
        done: u64,
        /// Segments in the shard.
        segments: u64,
    },
    /// A part file whose bytes are not those recorded.
    #[error("{}: checksum mismatch: the file changed since its shard wrote it; rerun that shard", path.display())]
    Checksum {
        /// The file.
        path: PathBuf,
    },
    /// The workload named by the manifests.
    #[error(transparent)]
    Workload(#[from] WorkloadError),
    /// A part file that does not hold what it should.
    #[error("{}: {detail}", path.display())]
    Part {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// Writing an output failed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// Building an output failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

fn list(v: &[u64]) -> String {
    v.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")
}

/// What a merge wrote.
#[derive(Debug)]
pub struct MergeSummary {
    /// The workload the shards ran.
    pub workload: Workload,
    /// Its plan.
    pub plan: Plan,
    /// Per case, as an unsharded run reduces them.
    pub envelopes: Vec<CaseEnvelope>,
    /// Shards merged.
    pub shards: u64,
    /// The run's finishing step runs the workload's simulations (the
    /// shards' manifests say so).
    pub simulations: bool,
    /// Files written, in order.
    pub files: Vec<PathBuf>,
}

/// The manifests of `dir`, checked to form one complete split, in shard order.
fn complete_split(dir: &Path) -> Result<Vec<(PathBuf, Manifest)>, MergeError> {
    let layout = Layout {
        root: dir.to_path_buf(),
    };
    let mut found: Vec<(u64, PathBuf, Manifest)> = Vec::new();
    if let Ok(entries) = std::fs::read_dir(layout.manifests()) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let Some(k) = name
                .strip_prefix("shard=")
                .and_then(|n| n.strip_suffix(".toml"))
                .and_then(|n| n.parse::<u64>().ok())
            else {
                continue;
            };
            let path = entry.path();
            if let Some(m) = Manifest::load(&path)? {
                found.push((k, path, m));
            }
        }
    }
    found.sort_by_key(|(k, _, _)| *k);
    let Some((_, first_path, first)) = found.first().cloned() else {
        return Err(MergeError::NoShards {
            dir: dir.to_path_buf(),
        });
    };
    let mut seen = vec![
        false;
        usize::try_from(first.shards)
            .unwrap_or(usize::MAX)
            .min(1 << 20)
    ];
    for (k, path, m) in &found {
        let foreign = |detail: String| MergeError::Foreign {
            path: path.clone(),
            detail,
        };
        if m.shards != first.shards {
            return Err(foreign(format!(
                "it is shard {} of {}, but {} is of {} shards",
                m.shard,
                m.shards,
                first_path.display(),
                first.shards
            )));
        }
        if m.workload_sha256 != first.workload_sha256 || m.robot_sha256 != first.robot_sha256 {
            return Err(foreign(format!(
                "its workload/robot sha256 {}/{} differ from {}/{} in {}",
                short(&m.workload_sha256),
                short(&m.robot_sha256),
                short(&first.workload_sha256),
                short(&first.robot_sha256),
                first_path.display()
            )));
        }
        if m.tables != first.tables
            || m.segment_stripes != first.segment_stripes
            || m.simulations != first.simulations
        {
            return Err(foreign(format!(
                "it writes {:?} in segments of {} stripes (simulations: {}), {} writes {:?} \
                 in segments of {} (simulations: {})",
                m.tables,
                m.segment_stripes,
                m.simulations,
                first_path.display(),
                first.tables,
                first.segment_stripes,
                first.simulations
            )));
        }
        let slot = usize::try_from(m.shard)
            .ok()
            .and_then(|s| seen.get_mut(s))
            .ok_or_else(|| foreign(format!("shard {} is not below {}", m.shard, m.shards)))?;
        if *k != m.shard || *slot {
            return Err(MergeError::Duplicate {
                path: path.clone(),
                detail: format!(
                    "it describes shard {}/{}, which is already there",
                    m.shard, m.shards
                ),
            });
        }
        *slot = true;
        if !m.complete() {
            return Err(MergeError::Incomplete {
                path: path.clone(),
                shard: m.shard,
                done: m.done.len() as u64,
                segments: m.segments,
            });
        }
    }
    let missing: Vec<u64> = (0..first.shards)
        .filter(|&k| !seen.get(k as usize).copied().unwrap_or(false))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing {
            dir: dir.to_path_buf(),
            count: first.shards,
            missing,
        });
    }
    Ok(found.into_iter().map(|(_, p, m)| (p, m)).collect())
}

fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}

/// Folds stripe rows, which must come in run order, into case totals;
/// every stripe of the plan exactly once.
struct Fold<'a> {
    plan: &'a Plan,
    totals: CaseTotals,
    /// The next stripe expected, `(job, stripe)`; `job == jobs.len()` at the end.
    next: (usize, u64),
    open: Option<(StripeEnvelope, Vec<bool>)>,
}

impl<'a> Fold<'a> {
    fn new(plan: &'a Plan) -> Self {
        let mut f = Self {
            plan,
            totals: CaseTotals::new(plan),
            next: (0, 0),
            open: None,
        };
        f.skip_empty_jobs();
        f
    }

    fn skip_empty_jobs(&mut self) {
        while self.next.0 < self.plan.jobs.len()
            && self.next.1 >= stripes_of(self.plan.jobs[self.next.0].samples)
        {
            self.next = (self.next.0 + 1, 0);
        }
    }

    fn describe(&self, (job, stripe): (usize, u64)) -> String {
        format!(
            "stripe {stripe} (samples from {}) of job {job}",
            stripe * STRIPE_SAMPLES
        )
    }

    fn row(&mut self, row: &StripeRow) -> Result<(), String> {
        let case = self
            .plan
            .cases
            .get(row.case as usize)
            .ok_or_else(|| format!("case_id {} is not a case of the workload", row.case))?;
        let key = (case.job, row.stripe);
        if self
            .open
            .as_ref()
            .is_some_and(|(s, _)| (s.job, s.stripe) != key)
        {
            self.close()?;
        }
        if self.open.is_none() {
            if key != self.next {
                return Err(if key < self.next {
                    format!("{} appears twice", self.describe(key))
                } else {
                    format!(
                        "{} follows {}: the stripes between are missing",
                        self.describe(key),
                        self.describe(self.next)
                    )
                });
            }
            let cases = self.plan.jobs[case.job].cases;
            self.open = Some((
                StripeEnvelope {
                    job: case.job,
                    stripe: row.stripe,
                    cases: vec![CaseEnvelope::default(); cases],
                },
                vec![false; cases * LEGS],
            ));
        }
        let first = self.plan.jobs[case.job].first_case;
        let description = self.describe(key);
        let (stripe, filled) = self
            .open
            .as_mut()
            .ok_or_else(|| "no open stripe".to_string())?;
        let c = row.case as usize - first;
        let slot = &mut filled[c * LEGS + row.actuator];
        if *slot {
            return Err(format!(
                "{description}: case {} actuator {} appears twice",
                row.case,
                row.actuator + 1
            ));
        }
        *slot = true;
        stripe.cases[c].counts = row.counts;
        stripe.cases[c].actuators[row.actuator] = row.envelope;
        Ok(())
    }

    fn close(&mut self) -> Result<(), String> {
        if let Some((stripe, filled)) = self.open.take() {
            let key = (stripe.job, stripe.stripe);
            if !filled.iter().all(|f| *f) {
                return Err(format!(
                    "{} lacks rows for some case or actuator",
                    self.describe(key)
                ));
            }
            self.totals.add(self.plan, &stripe);
            self.next = (key.0, key.1 + 1);
            self.skip_empty_jobs();
        }
        Ok(())
    }

    fn finish(mut self) -> Result<Vec<CaseEnvelope>, String> {
        self.close()?;
        if self.next.0 < self.plan.jobs.len() {
            return Err(format!(
                "the shards end before {}",
                self.describe(self.next)
            ));
        }
        Ok(self.totals.envelopes)
    }
}

fn read_batches(path: &Path) -> Result<Vec<arrow::record_batch::RecordBatch>, MergeError> {
    let part = |detail: String| MergeError::Part {
        path: path.to_path_buf(),
        detail,
    };
    let file = std::fs::File::open(path).map_err(|e| part(format!("cannot open: {e}")))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .and_then(|b| b.build())
        .map_err(|e| part(format!("not a readable Parquet file: {e}")))?;
    reader
        .map(|b| b.map_err(|e| part(format!("cannot read: {e}"))))
        .collect()
}

/// Merges the complete split in `dir` into `out`: `envelopes.parquet`,
/// and `workspace.parquet` / `samples.parquet` if the shards wrote them.
/// `workload` overrides the workload file the manifests name (it must be
/// the same text).
pub fn merge(dir: &Path, out: &Path, workload: Option<&Path>) -> Result<MergeSummary, MergeError> {
    let split = complete_split(dir)?;
    let (first_path, first) = &split[0];
    let workload_path = workload.map_or_else(|| PathBuf::from(&first.workload), Path::to_path_buf);
    let workload = Workload::from_file(&workload_path, &crate::io::TableFiles)?;
    let expected = Manifest::describe(&workload);
    if expected.workload_sha256 != first.workload_sha256
        || expected.robot_sha256 != first.robot_sha256
    {
        return Err(MergeError::Foreign {
            path: first_path.clone(),
            detail: format!(
                "the shards ran workload/robot sha256 {}/{}, but {} and its robot now hash to {}/{}",
                short(&first.workload_sha256),
                short(&first.robot_sha256),
                workload_path.display(),
                short(&expected.workload_sha256),
                short(&expected.robot_sha256)
            ),
        });
    }
    let plan = Plan::new(&workload);
    let layout = Layout {
        root: dir.to_path_buf(),
    };
    // Segments of every shard in run order, files verified.
    let mut segments = Vec::new();
    for (path, m) in &split {
        let stripes = Shard {
            index: m.shard,
            count: m.shards,
        }
        .stripes(&plan);
        if m.stripes != [stripes.start, stripes.end] {
            return Err(MergeError::Foreign {
                path: path.clone(),
                detail: format!(
                    "it covers stripes {:?}, the workload's shard {}/{} is {stripes:?}",
                    m.stripes, m.shard, m.shards
                ),
            });
        }
        let mut done = m.done.clone();
        done.sort_by_key(|s| s.segment);
        done.dedup_by_key(|s| s.segment);
        for s in &done {
            if s.files.len() != m.tables.len() {
                return Err(MergeError::Foreign {
                    path: path.clone(),
                    detail: format!(
                        "segment {} lists {} files for {} tables",
                        s.segment,
                        s.files.len(),
                        m.tables.len()
                    ),
                });
            }
            for f in &s.files {
                let file = layout.resolve(&f.path);
                if !file_sha256(&file).is_ok_and(|h| h == f.sha256) {
                    return Err(MergeError::Checksum { path: file });
                }
            }
        }
        segments.extend(done);
    }

    let mut fold = Fold::new(&plan);
    let mut last_part = first_path.clone();
    for s in &segments {
        let path = layout.resolve(&s.files[0].path);
        for batch in read_batches(&path)? {
            let rows = output::read_stripe_rows(&batch).map_err(|detail| MergeError::Part {
                path: path.clone(),
                detail,
            })?;
            for row in &rows {
                fold.row(row).map_err(|detail| MergeError::Part {
                    path: path.clone(),
                    detail,
                })?;
            }
        }
        last_part = path;
    }
    let envelopes = fold.finish().map_err(|detail| MergeError::Part {
        path: last_part,
        detail,
    })?;

    std::fs::create_dir_all(out).map_err(|error| IoError::Io {
        path: out.to_path_buf(),
        action: "cannot create the output folder",
        error,
    })?;
    let provenance = output::run_provenance(&workload);
    let mut files = Vec::new();
    for (t, table) in first.tables.iter().enumerate().skip(1).rev() {
        let schema = match table.as_str() {
            "samples" => output::samples_schema(&workload.robot),
            "capacity" => output::capacity_map_schema(),
            _ => output::WorkspaceColumns::new(&workload).schema(),
        };
        let path = out.join(format!("{table}.parquet"));
        let mut writer = TableWriter::create(&path, schema, &provenance)?;
        for s in &segments {
            for batch in read_batches(&layout.resolve(&s.files[t].path))? {
                writer.write(&batch)?;
            }
        }
        writer.finish()?;
        files.push(path);
    }
    let path = out.join("envelopes.parquet");
    let table = output::envelope_table(&workload, &plan, &envelopes)?;
    crate::io::write_batch(&path, &table, &provenance)?;
    files.push(path);
    Ok(MergeSummary {
        workload,
        plan,
        envelopes,
        shards: first.shards,
        simulations: first.simulations,
        files,
    })
}
