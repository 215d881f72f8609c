//! A design study: a workload whose `[design]` table names a robot family
//! and the ranges its parameters sweep; the rest of the workload is the
//! duty every variant is evaluated on, unchanged. See `docs/design.md`.

use std::path::{Path, PathBuf};

use super::family::{Family, Parameters};
use super::sampling::{unit_points, Sampling, MAX_HALTON_DIMENSIONS};
use crate::files::DataFiles;
use crate::math::Real;
use crate::model::reader::{parse_toml, read_text, TableReader};
use crate::model::ModelError;
use crate::workload::{GivenRobot, Workload, WorkloadError};

/// Most variants a study may have.
pub const MAX_VARIANTS: usize = 1_000_000;

/// What makes a variant feasible beyond reaching home.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Requirements {
    /// Least share of the duty's samples computed without a status (1: all).
    pub min_coverage: Real,
    /// Largest condition number of the scaled `J_r^{-1}` allowed, if any.
    pub max_condition: Option<Real>,
}

/// A validated design study.
#[derive(Clone, Debug)]
pub struct Study {
    /// The workload's `name`.
    pub name: String,
    /// The workload file.
    pub path: PathBuf,
    /// Its text, for provenance.
    pub text: String,
    /// The family `design.family` names.
    pub family: Family,
    /// How the variants were drawn.
    pub sampling: Sampling,
    /// The parameters that vary, as indices into the family's parameters.
    pub varied: Vec<usize>,
    /// Every variant's parameters, in variant order.
    pub variants: Vec<Parameters>,
    /// Feasibility beyond reaching home.
    pub requirements: Requirements,
    /// The workload without `[design]`: each variant's duty.
    duty: toml::Table,
}

impl Study {
    /// Reads and validates a design workload and its family file.
    pub fn from_file(path: &Path) -> Result<Self, ModelError> {
        Self::from_toml_str(&read_text(path)?, path)
    }

    /// Validates design-workload text; `path` names the file and anchors
    /// the family's path.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, ModelError> {
        let mut duty = parse_toml(text, path)?;
        let design = duty.remove("design");
        let name = duty
            .get("name")
            .and_then(|v| v.as_str())
            .unwrap_or_default()
            .to_string();
        let Some(toml::Value::Table(design)) = design else {
            let root = TableReader::new(path, String::new(), &duty);
            return Err(root.error(
                "design",
                "missing; a design study needs a [design] table (see docs/design.md)",
            ));
        };
        let mut t = TableReader::new(path, "design".to_string(), &design);
        let base_dir = path.parent().unwrap_or(Path::new(""));
        let family = Family::from_file(&base_dir.join(t.string("family")?))?;
        let sampling = match t.string("sampling")? {
            "grid" => Sampling::Grid,
            "sobol" => Sampling::Sobol,
            "halton" => Sampling::Halton,
            "latin_hypercube" => {
                let seed = t.optional_number("seed")?.unwrap_or(0.0);
                if !(seed >= 0.0 && seed.fract() == 0.0 && seed < 2f64.powi(53)) {
                    return Err(t.error(
                        "seed",
                        format!("a whole number from 0 to 2^53, found {seed}"),
                    ));
                }
                Sampling::LatinHypercube { seed: seed as u64 }
            }
            other => {
                return Err(t.error(
                    "sampling",
                    format!(
                        "`{other}`: expected \"grid\", \"sobol\", \"halton\" or \"latin_hypercube\""
                    ),
                ))
            }
        };
        let count = match sampling {
            Sampling::Grid => None,
            _ => Some(t.count("variants")?),
        };
        let min_coverage = t.optional_number("min_coverage")?.unwrap_or(1.0);
        if !(0.0..=1.0).contains(&min_coverage) {
            return Err(t.error(
                "min_coverage",
                format!("a share from 0 to 1, found {min_coverage}"),
            ));
        }
        let max_condition = t.optional_number("max_condition")?;
        if let Some(c) = max_condition.filter(|c| *c < 1.0) {
            return Err(t.error(
                "max_condition",
                format!("a condition number is at least 1, found {c}"),
            ));
        }
        let mut p = t.table("parameters")?;
        let mut ranges: Vec<(usize, [Real; 2], usize)> = Vec::new();
        let names = family.kind.parameters();
        for (k, key) in names.iter().enumerate() {
            let range = if sampling == Sampling::Grid {
                match p.optional_number_or_array::<3>(key)? {
                    Some(Err([lo, hi, steps])) => {
                        if steps < 1.0 || steps.fract() != 0.0 {
                            return Err(p.error(
                                key,
                                format!("steps must be a whole number >= 1, found {steps}"),
                            ));
                        }
                        Some(([lo, hi], steps as usize))
                    }
                    Some(Ok(x)) => Some(([x, x], 1)),
                    None => None,
                }
            } else {
                p.optional_number_or_array::<2>(key)?
                    .map(|r| (r.map_or_else(|a| a, |x| [x, x]), 0))
            };
            let Some(([lo, hi], steps)) = range else {
                continue;
            };
            if lo > hi {
                return Err(p.error(
                    key,
                    format!("expected [min, max] with min <= max, found [{lo}, {hi}]"),
                ));
            }
            for x in [lo, hi] {
                let mut values = family.nominal;
                values[k] = x;
                if let Err((j, problem)) = family.kind.check(&values) {
                    if j == k {
                        return Err(p.error(key, problem));
                    }
                }
            }
            ranges.push((k, [lo, hi], steps));
        }
        p.finish()?;
        t.finish()?;
        if ranges.is_empty() {
            return Err(TableReader::new(path, "design".to_string(), &design).error(
                "parameters",
                format!(
                    "name at least one parameter to vary (of {})",
                    names.join(", ")
                ),
            ));
        }
        if sampling == Sampling::Halton && ranges.len() > MAX_HALTON_DIMENSIONS {
            return Err(t_error(
                path,
                "design.sampling",
                &format!("Halton points are given for at most {MAX_HALTON_DIMENSIONS} parameters"),
            ));
        }
        let variants = variants(&family, sampling, &ranges, count);
        if variants.is_empty() || variants.len() > MAX_VARIANTS {
            return Err(t_error(
                path,
                "design",
                &format!(
                    "a study has 1 to {MAX_VARIANTS} variants, this one {}",
                    variants.len()
                ),
            ));
        }
        if let Some((v, (k, problem))) = variants
            .iter()
            .enumerate()
            .find_map(|(v, x)| family.kind.check(x).err().map(|e| (v, e)))
        {
            return Err(t_error(
                path,
                &format!("design.parameters.{}", names[k]),
                &format!("variant {v}: {problem} (the ranges of two parameters cross)"),
            ));
        }
        Ok(Self {
            name,
            path: path.to_path_buf(),
            text: text.to_string(),
            family,
            sampling,
            varied: ranges.iter().map(|r| r.0).collect(),
            variants,
            requirements: Requirements {
                min_coverage,
                max_condition,
            },
            duty,
        })
    }

    /// The robot-file name of variant `v`.
    pub fn member_name(&self, v: usize) -> String {
        format!("{}-{v:06}", self.family.name)
    }

    /// Variant `v`'s robot file text.
    pub fn robot_toml(&self, v: usize) -> Result<String, ModelError> {
        self.family
            .robot_toml(&self.variants[v], &self.member_name(v))
    }

    /// The duty on the family's nominal member (to check the duty itself).
    pub fn nominal_workload(&self, files: &dyn DataFiles) -> Result<Workload, WorkloadError> {
        self.workload_of(
            &self.family.nominal,
            &format!("{}-nominal", self.family.name),
            files,
        )
    }

    /// Variant `v`'s duty: the workload with the variant's robot. `files`
    /// reads the duty's data files.
    pub fn workload(&self, v: usize, files: &dyn DataFiles) -> Result<Workload, WorkloadError> {
        self.workload_of(&self.variants[v], &self.member_name(v), files)
    }

    fn workload_of(
        &self,
        values: &Parameters,
        name: &str,
        files: &dyn DataFiles,
    ) -> Result<Workload, WorkloadError> {
        // A member has no robot file: it is named `FAMILY#member` and its
        // provenance is the family file (`robot_toml` writes it out).
        let path = PathBuf::from(format!("{}#{name}", self.family.path.display()));
        let robot = self.family.member(values, name, &path)?;
        Workload::from_table(
            &self.duty,
            &self.text,
            &self.path,
            files,
            Some(GivenRobot {
                path,
                text: self.family.text.clone(),
                robot,
            }),
        )
    }
}

fn t_error(path: &Path, field: &str, problem: &str) -> ModelError {
    ModelError::Field {
        path: path.to_path_buf(),
        field: field.to_string(),
        problem: problem.to_string(),
    }
}

/// Every variant: the family's nominal values with the varied ones drawn
/// from their ranges.
fn variants(
    family: &Family,
    sampling: Sampling,
    ranges: &[(usize, [Real; 2], usize)],
    count: Option<usize>,
) -> Vec<Parameters> {
    let at = |u: &[Real]| -> Parameters {
        let mut values = family.nominal;
        for ((k, [lo, hi], _), x) in ranges.iter().zip(u) {
            values[*k] = lo + (hi - lo) * x;
        }
        values
    };
    match sampling {
        Sampling::Grid => {
            let total: usize = ranges
                .iter()
                .map(|r| r.2)
                .try_fold(1usize, |a, s| a.checked_mul(s))
                .unwrap_or(usize::MAX);
            if total > MAX_VARIANTS {
                return vec![family.nominal; MAX_VARIANTS + 1];
            }
            (0..total)
                .map(|mut i| {
                    let mut u = vec![0.0; ranges.len()];
                    for (d, (_, _, steps)) in ranges.iter().enumerate().rev() {
                        let s = i % steps;
                        i /= steps;
                        u[d] = if *steps == 1 {
                            0.0
                        } else {
                            s as Real / (steps - 1) as Real
                        };
                    }
                    at(&u)
                })
                .collect()
        }
        _ => {
            let n = count.unwrap_or(0).min(MAX_VARIANTS + 1);
            unit_points(sampling, ranges.len(), n)
                .iter()
                .map(|u| at(u))
                .collect()
        }
    }
}

/// Applies `--set name=value,...` to the family's nominal member.
pub fn parameters_with(family: &Family, settings: &str) -> Result<Parameters, String> {
    let mut values = family.nominal;
    for item in settings.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let Some((key, value)) = item.split_once('=') else {
            return Err(format!("`{item}`: expected name=value"));
        };
        let (key, value) = (key.trim(), value.trim());
        let Some(k) = family.parameter(key) else {
            return Err(format!(
                "`{key}` is not a parameter of this family (one of {})",
                family.kind.parameters().join(", ")
            ));
        };
        values[k] = value
            .parse::<Real>()
            .map_err(|_| format!("`{key}`: `{value}` is not a number"))?;
    }
    let names = family.kind.parameters();
    family
        .kind
        .check(&values)
        .map_err(|(k, problem)| format!("`{}`: {problem}", names[k]))?;
    Ok(values)
}
