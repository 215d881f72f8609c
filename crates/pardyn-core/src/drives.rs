//! Drive selection: per actuator, the smallest drive of a catalogue that
//! covers the run's envelope with a margin.
//!
//! A drive covers actuator i when, with every requirement multiplied by
//! `1 + margin`: peak `|tau|` <= `peak_force`, RMS `|tau|` (over the
//! trajectories) <= `continuous_force`, peak `|qd|` <= `max_speed`, and the
//! stroke used (`q_max - q_min`) <= `stroke`. Smallest means least `mass`
//! (the first listed of equals). The binding criterion is the one the
//! chosen drive uses most of (requirement / rating).

use std::path::{Path, PathBuf};

use crate::math::{Real, LEGS};

/// Why a catalogue cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DriveError {
    /// The file could not be read.
    #[error("{path}: cannot read the drive catalogue: {error}")]
    Read {
        /// The catalogue.
        path: PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
    /// A row, a column or the header is wrong.
    #[error("{path}: {place}: {problem}")]
    Field {
        /// The catalogue.
        path: PathBuf,
        /// `line N, column `c`` or `header`.
        place: String,
        /// What is wrong.
        problem: String,
    },
}

/// One drive of a catalogue, in the actuators' units (N or N m, m/s or
/// rad/s, m or rad).
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    /// Name or part number.
    pub name: String,
    /// Largest effort it can give at any time.
    pub peak_force: Real,
    /// Largest effort it can give continuously (compared with the RMS).
    pub continuous_force: Real,
    /// Largest joint speed.
    pub max_speed: Real,
    /// Length (or angle) of travel.
    pub stroke: Real,
    /// kg: what "smallest" means.
    pub mass: Real,
}

/// A drive catalogue read from CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct Catalogue {
    /// The file.
    pub path: PathBuf,
    /// Its text, for provenance.
    pub text: String,
    /// The drives, in file order.
    pub drives: Vec<Drive>,
}

/// The columns a catalogue must have (others are ignored).
pub const COLUMNS: [&str; 6] = [
    "name",
    "peak_force",
    "continuous_force",
    "max_speed",
    "stroke",
    "mass",
];

impl Catalogue {
    /// Reads a catalogue: a CSV file with a header row holding at least
    /// [`COLUMNS`] (any order); lines starting with `#` are comments.
    pub fn from_file(path: &Path) -> Result<Self, DriveError> {
        let text = std::fs::read_to_string(path).map_err(|error| DriveError::Read {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_csv_str(&text, path)
    }

    /// Reads catalogue text; `path` names the file in messages.
    pub fn from_csv_str(text: &str, path: &Path) -> Result<Self, DriveError> {
        let error = |place: String, problem: String| DriveError::Field {
            path: path.to_path_buf(),
            place,
            problem,
        };
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header = reader
            .headers()
            .map_err(|e| error("header".into(), e.to_string()))?
            .clone();
        let mut index = [0; 6];
        for (k, name) in COLUMNS.iter().enumerate() {
            index[k] = header.iter().position(|h| h == *name).ok_or_else(|| {
                error(
                    "header".into(),
                    format!(
                        "no column `{name}` (a catalogue needs {})",
                        COLUMNS.join(", ")
                    ),
                )
            })?;
        }
        let mut drives: Vec<Drive> = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                error(format!("line {line}"), e.to_string())
            })?;
            let line = record.position().map_or(0, |p| p.line());
            let cell = |k: usize| record.get(index[k]).unwrap_or("");
            let number = |k: usize| -> Result<Real, DriveError> {
                let place = format!("line {line}, column `{}`", COLUMNS[k]);
                let x: Real = cell(k)
                    .parse()
                    .map_err(|_| error(place.clone(), format!("`{}` is not a number", cell(k))))?;
                if x.is_finite() && x > 0.0 {
                    Ok(x)
                } else {
                    Err(error(
                        place,
                        format!("must be positive and finite, found {x}"),
                    ))
                }
            };
            let name = cell(0).to_string();
            if name.is_empty() {
                return Err(error(format!("line {line}, column `name`"), "empty".into()));
            }
            if drives.iter().any(|d| d.name == name) {
                return Err(error(
                    format!("line {line}, column `name`"),
                    format!("the drive `{name}` is listed twice"),
                ));
            }
            drives.push(Drive {
                name,
                peak_force: number(1)?,
                continuous_force: number(2)?,
                max_speed: number(3)?,
                stroke: number(4)?,
                mass: number(5)?,
            });
        }
        if drives.is_empty() {
            return Err(error("rows".into(), "the catalogue lists no drive".into()));
        }
        Ok(Self {
            path: path.to_path_buf(),
            text: text.to_string(),
            drives,
        })
    }
}

/// What a drive must cover.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Criterion {
    /// Peak `|tau|` against `peak_force`.
    Peak,
    /// RMS `|tau|` against `continuous_force`.
    Rms,
    /// Peak `|qd|` against `max_speed`.
    Speed,
    /// Stroke used against `stroke`.
    Stroke,
}

impl Criterion {
    /// Every criterion, in reporting order.
    pub const ALL: [Criterion; 4] = [
        Criterion::Peak,
        Criterion::Rms,
        Criterion::Speed,
        Criterion::Stroke,
    ];

    /// The name written in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            Criterion::Peak => "peak_force",
            Criterion::Rms => "continuous_force",
            Criterion::Speed => "max_speed",
            Criterion::Stroke => "stroke",
        }
    }

    fn rating(self, d: &Drive) -> Real {
        match self {
            Criterion::Peak => d.peak_force,
            Criterion::Rms => d.continuous_force,
            Criterion::Speed => d.max_speed,
            Criterion::Stroke => d.stroke,
        }
    }

    /// What the actuator needs (before the margin); `None`: not checked.
    fn need(self, r: &Requirement) -> Option<Real> {
        match self {
            Criterion::Peak => Some(r.peak),
            Criterion::Rms => r.rms,
            Criterion::Speed => Some(r.speed),
            Criterion::Stroke => Some(r.stroke),
        }
    }
}

/// One actuator's needs over every case of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Requirement {
    /// Largest `|tau|` over every case.
    pub peak: Real,
    /// Largest RMS `|tau|` over the trajectory cases; `None` without any
    /// (an RMS over grid poses is not a duty cycle).
    pub rms: Option<Real>,
    /// Largest `|qd|` over every case.
    pub speed: Real,
    /// `q_max - q_min` over every case.
    pub stroke: Real,
}

impl Requirement {
    /// The value `criterion` compares, before the margin.
    pub fn get(&self, criterion: Criterion) -> Option<Real> {
        criterion.need(self)
    }
}

/// The outcome for one actuator.
#[derive(Clone, Debug, PartialEq)]
pub enum Choice {
    /// The smallest drive that fits.
    Fits {
        /// Index in the catalogue.
        drive: usize,
        /// The criterion with the highest utilisation.
        binding: Criterion,
        /// Requirement times `1 + margin` over the rating, at `binding` (<= 1).
        utilisation: Real,
    },
    /// No drive fits; why, in words.
    NoFit(String),
}

/// The smallest drive that covers `need` with `margin` (a fraction:
/// 0.2 asks for 20 % above every requirement).
pub fn select(catalogue: &Catalogue, need: Option<&Requirement>, margin: Real) -> Choice {
    let Some(need) = need else {
        return Choice::NoFit("no sample of any case was computed for this actuator".into());
    };
    let factor = 1.0 + margin;
    let usage = |d: &Drive, c: Criterion| c.need(need).map(|x| x * factor / c.rating(d));
    let mut best: Option<(usize, Criterion, Real)> = None;
    for (k, d) in catalogue.drives.iter().enumerate() {
        let mut binding: Option<(Criterion, Real)> = None;
        let mut fits = true;
        for c in Criterion::ALL {
            if let Some(u) = usage(d, c) {
                fits &= u <= 1.0;
                if binding.is_none_or(|(_, b)| u > b) {
                    binding = Some((c, u));
                }
            }
        }
        let Some((c, u)) = binding else { continue };
        if fits && best.is_none_or(|(b, _, _)| d.mass < catalogue.drives[b].mass) {
            best = Some((k, c, u));
        }
    }
    if let Some((drive, binding, utilisation)) = best {
        return Choice::Fits {
            drive,
            binding,
            utilisation,
        };
    }
    Choice::NoFit(why_nothing_fits(catalogue, need, factor))
}

/// How drives are chosen for a robot's actuators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DriveChoice {
    /// One part number for every actuator of a kind (linear or rotary), as
    /// hexapod builders buy them: [`select_common`] per kind.
    #[default]
    Common,
    /// Each actuator its own lightest drive ([`select`]).
    PerActuator,
}

impl DriveChoice {
    /// The name written in workloads and provenance.
    pub fn as_str(self) -> &'static str {
        match self {
            DriveChoice::Common => "common",
            DriveChoice::PerActuator => "per_actuator",
        }
    }
}

/// Each actuator's drive as `choice` asks; `groups[i]` says which
/// actuators may share a part number (those of one drive kind).
pub fn select_all(
    catalogue: &Catalogue,
    needs: &[Option<Requirement>; LEGS],
    margin: Real,
    choice: DriveChoice,
    groups: &[usize; LEGS],
) -> [Choice; LEGS] {
    match choice {
        DriveChoice::PerActuator => {
            std::array::from_fn(|i| select(catalogue, needs[i].as_ref(), margin))
        }
        DriveChoice::Common => {
            let mut out: [Choice; LEGS] = std::array::from_fn(|_| Choice::NoFit(String::new()));
            for &g in groups {
                let mine: [Option<Requirement>; LEGS] =
                    std::array::from_fn(|i| needs[i].filter(|_| groups[i] == g));
                let chosen = select_common(catalogue, &mine, margin);
                for (i, c) in chosen.into_iter().enumerate() {
                    if groups[i] == g {
                        out[i] = c;
                    }
                }
            }
            out
        }
    }
}

/// One drive for every actuator (one part number, as hexapods are built):
/// the lightest that covers the largest of their requirements, criterion
/// by criterion, with `margin`. Each actuator's choice names that drive
/// with its own binding criterion and utilisation; an actuator no sample
/// was computed for does not take part and gets a `NoFit`.
pub fn select_common(
    catalogue: &Catalogue,
    needs: &[Option<Requirement>; LEGS],
    margin: Real,
) -> [Choice; LEGS] {
    let largest = needs.iter().flatten().copied().reduce(|a, b| Requirement {
        peak: a.peak.max(b.peak),
        rms: match (a.rms, b.rms) {
            (Some(x), Some(y)) => Some(x.max(y)),
            (x, y) => x.or(y),
        },
        speed: a.speed.max(b.speed),
        stroke: a.stroke.max(b.stroke),
    });
    let common = select(catalogue, largest.as_ref(), margin);
    std::array::from_fn(|i| match (&common, &needs[i]) {
        (Choice::Fits { drive, .. }, Some(need)) => {
            let d = &catalogue.drives[*drive];
            let (binding, utilisation) = Criterion::ALL
                .iter()
                .filter_map(|c| c.need(need).map(|x| (*c, x * (1.0 + margin) / c.rating(d))))
                .fold((Criterion::Peak, Real::NEG_INFINITY), |m, x| {
                    if x.1 > m.1 {
                        x
                    } else {
                        m
                    }
                });
            Choice::Fits {
                drive: *drive,
                binding,
                utilisation,
            }
        }
        (_, None) => select(catalogue, None, margin),
        (no_fit, Some(_)) => no_fit.clone(),
    })
}

/// The criteria that no drive meets, or (if each is met by some drive)
/// the drive that comes closest and where it falls short.
fn why_nothing_fits(catalogue: &Catalogue, need: &Requirement, factor: Real) -> String {
    let mut beyond = Vec::new();
    for c in Criterion::ALL {
        let Some(x) = c.need(need) else { continue };
        let Some((best, rating)) = catalogue.drives.iter().map(|d| (d, c.rating(d))).fold(
            None,
            |m: Option<(&Drive, Real)>, (d, r)| match m {
                Some((_, mr)) if mr >= r => m,
                _ => Some((d, r)),
            },
        ) else {
            return "the catalogue lists no drive".into();
        };
        if x * factor > rating {
            beyond.push(format!(
                "{} needs {:.6} x {factor} = {:.6} but the largest is {:.6} (`{}`)",
                c.as_str(),
                x,
                x * factor,
                rating,
                best.name
            ));
        }
    }
    if !beyond.is_empty() {
        return format!("no drive fits: {}", beyond.join("; "));
    }
    // Each criterion alone is met by some drive, but none meets all: name
    // the drive whose worst shortfall is least.
    let worst = |d: &Drive| {
        Criterion::ALL
            .iter()
            .filter_map(|c| c.need(need).map(|x| (*c, x * factor / c.rating(d))))
            .fold((Criterion::Peak, 0.0), |m, x| if x.1 > m.1 { x } else { m })
    };
    let Some((d, (c, u))) = catalogue.drives.iter().map(|d| (d, worst(d))).fold(
        None,
        |m: Option<(&Drive, (Criterion, Real))>, x| match m {
            Some(b) if b.1 .1 <= x.1 .1 => Some(b),
            _ => Some(x),
        },
    ) else {
        return "the catalogue lists no drive".into();
    };
    format!(
        "no drive fits: each criterion is met by some drive but none meets all; closest `{}` \
         needs {:.1} % of its {}",
        d.name,
        u * 100.0,
        c.as_str()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "\
# EXAMPLE catalogue for the tests, not vendor data.
name, peak_force, continuous_force, max_speed, stroke, mass, note
S, 1000, 400, 0.5, 0.3, 4, small
M, 2000, 900, 0.5, 0.3, 7, medium
L, 4000, 1500, 1.0, 0.6, 12, large
M-fast, 2000, 900, 1.0, 0.6, 9, costly
";

    fn catalogue() -> Catalogue {
        Catalogue::from_csv_str(CSV, Path::new("drives.csv")).expect("catalogue")
    }

    fn need(peak: Real, rms: Option<Real>, speed: Real, stroke: Real) -> Requirement {
        Requirement {
            peak,
            rms,
            speed,
            stroke,
        }
    }

    /// The chosen drive's name, or why none fits.
    fn name(c: &Choice) -> String {
        match c {
            Choice::Fits { drive, .. } => catalogue().drives[*drive].name.clone(),
            Choice::NoFit(why) => why.clone(),
        }
    }

    #[test]
    fn the_lightest_drive_covering_every_criterion_with_the_margin() {
        let c = catalogue();
        // 900 N peak x 1.2 = 1080 N: S (1000 N) is short, M covers it.
        let n = need(900.0, Some(300.0), 0.3, 0.2);
        assert_eq!(name(&select(&c, Some(&n), 0.2)), "M");
        // Without margin S covers it; its binding criterion is the peak at 90 %.
        assert_eq!(
            select(&c, Some(&n), 0.0),
            Choice::Fits {
                drive: 0,
                binding: Criterion::Peak,
                utilisation: 0.9
            }
        );
        // 0.6 m/s rules out S and M; M-fast (9 kg) is lighter than L (12 kg).
        let fast = need(900.0, Some(300.0), 0.6, 0.2);
        assert_eq!(
            select(&c, Some(&fast), 0.0),
            Choice::Fits {
                drive: 3,
                binding: Criterion::Speed,
                utilisation: 0.6
            }
        );
        // Without trajectories the RMS is not checked.
        assert_eq!(
            name(&select(&c, Some(&need(900.0, None, 0.3, 0.2)), 0.0)),
            "S"
        );
    }

    #[test]
    fn no_drive_fits_says_which_criterion_and_the_largest_rating() {
        let c = catalogue();
        // 3500 N x 1.2 = 4200 N is above the strongest drive, L's 4000 N.
        let why = name(&select(&c, Some(&need(3500.0, Some(300.0), 0.3, 0.2)), 0.2));
        assert!(why.starts_with("no drive fits"), "{why}");
        assert!(
            why.contains("peak_force needs 3500.000000 x 1.2 = 4200.000000")
                && why.contains("largest is 4000.000000 (`L`)"),
            "{why}"
        );
        assert!(!why.contains("max_speed"), "{why}");
        // 2000 N needs `strong`, 0.8 m/s needs `fast`: each is met by some
        // drive, none by both; `strong` falls shorter (0.8 / 0.5 = 160 %)
        // than `fast` (2000 / 1000 = 200 %).
        let two = Catalogue::from_csv_str(
            "name,peak_force,continuous_force,max_speed,stroke,mass\n\
             strong,4000,1500,0.5,0.6,12\nfast,1000,400,1.0,0.6,5\n",
            Path::new("two.csv"),
        )
        .expect("two");
        let why = match select(&two, Some(&need(2000.0, None, 0.8, 0.2)), 0.0) {
            Choice::NoFit(why) => why,
            other => panic!("{other:?}"),
        };
        assert!(
            why.contains("none meets all")
                && why.contains("closest `strong` needs 160.0 % of its max_speed"),
            "{why}"
        );
        assert!(name(&select(&c, None, 0.0)).contains("no sample"));
    }

    #[test]
    fn bad_catalogues_name_the_file_the_line_and_the_column() {
        let e = Catalogue::from_csv_str("name,peak_force\nA,1\n", Path::new("c.csv"))
            .expect_err("columns missing");
        assert_eq!(
            e.to_string(),
            "c.csv: header: no column `continuous_force` (a catalogue needs name, peak_force, \
             continuous_force, max_speed, stroke, mass)"
        );
        let e = Catalogue::from_csv_str(
            "name,peak_force,continuous_force,max_speed,stroke,mass\nA,1,1,1,1,1\nB,1,-2,1,1,1\n",
            Path::new("c.csv"),
        )
        .expect_err("negative");
        assert_eq!(
            e.to_string(),
            "c.csv: line 3, column `continuous_force`: must be positive and finite, found -2"
        );
        let e = Catalogue::from_csv_str(
            "name,peak_force,continuous_force,max_speed,stroke,mass\nA,1,x,1,1,1\n",
            Path::new("c.csv"),
        )
        .expect_err("text");
        assert!(e
            .to_string()
            .contains("line 2, column `continuous_force`: `x` is not a number"));
        let e = Catalogue::from_csv_str(
            "name,peak_force,continuous_force,max_speed,stroke,mass\nA,1,1,1,1,1\nA,2,2,2,2,2\n",
            Path::new("c.csv"),
        )
        .expect_err("twice");
        assert!(e.to_string().contains("listed twice"));
    }
}
