//! Every bad robot file is refused with a message naming the file, the
//! field (as the engine forms it: legs count from 1, vector components from
//! 0, e.g. `legs[3].cylinder.inertia`, `legs[2].base[1]`) and the problem.
//!
//! Each bad file is a one-line difference from one valid base file
//! ([`Doc::base`], a 6-UPS robot using every optional key), addressed by the
//! same dotted path the engine reports: `doc.set("legs[3].cylinder",
//! "inertia", "...")` is expected to fail on `legs[3].cylinder.inertia`.

use std::path::Path;

use pardyn::Robot;

/// A robot file as sections (the top level, `[platform]`, each `[[legs]]`
/// block and its `[legs.*]` bodies), each known by its field path.
#[derive(Clone, Debug)]
struct Doc {
    sections: Vec<Section>,
}

#[derive(Clone, Debug)]
struct Section {
    /// Field path: "" (top level), "platform", "legs[3]", "legs[3].rod".
    path: String,
    /// The header line, empty for the top level.
    header: String,
    /// `key = value` lines, values as TOML text.
    keys: Vec<(String, String)>,
}

fn section(path: &str, header: &str, keys: &[(&str, &str)]) -> Section {
    Section {
        path: path.to_string(),
        header: header.to_string(),
        keys: keys
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    }
}

const LEG_INERTIA: &str = "[[8.0e-5, 0.0, 0.0], [0.0, 8.0e-5, 0.0], [0.0, 0.0, 2.0e-6]]";

/// Base joints and platform joints of the base robot's six legs.
const GEOMETRY: [([f64; 3], [f64; 3]); 6] = [
    ([0.483, -0.129, 0.0], [0.212, -0.212, 0.0]),
    ([0.483, 0.129, 0.0], [0.212, 0.212, 0.0]),
    ([-0.129, 0.483, 0.0], [0.078, 0.290, 0.0]),
    ([-0.354, 0.354, 0.0], [-0.290, 0.078, 0.0]),
    ([-0.354, -0.354, 0.0], [-0.290, -0.078, 0.0]),
    ([-0.129, -0.483, 0.0], [0.078, -0.290, 0.0]),
];

fn vec3(x: [f64; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", x[0], x[1], x[2])
}

/// The sections of a valid UPS leg number `n` (from 1).
fn ups_leg(n: usize) -> Vec<Section> {
    let (base, platform) = GEOMETRY[n - 1];
    let u_axis = [-base[1], base[0], 0.0];
    let (base, platform, u_axis) = (vec3(base), vec3(platform), vec3(u_axis));
    let mut main = vec![
        ("kind", "\"UPS\""),
        ("base", base.as_str()),
        ("platform", platform.as_str()),
        ("u_axis", u_axis.as_str()),
    ];
    // Leg 1 uses every optional key.
    if n == 1 {
        main.extend([
            ("stroke", "[0.40, 1.10]"),
            ("force_limit", "20.0"),
            ("viscous", "0.5"),
            ("coulomb", "0.1"),
        ]);
    }
    let p = format!("legs[{n}]");
    vec![
        section(&p, "[[legs]]", &main),
        section(
            &format!("{p}.cylinder"),
            "[legs.cylinder]",
            &[("mass", "0.020"), ("com", "0.10"), ("inertia", LEG_INERTIA)],
        ),
        section(
            &format!("{p}.rod"),
            "[legs.rod]",
            &[("mass", "0.010"), ("com", "0.12"), ("inertia", LEG_INERTIA)],
        ),
    ]
}

/// The sections of a valid RUS leg number `n`.
fn rus_leg(n: usize) -> Vec<Section> {
    let p = format!("legs[{n}]");
    vec![
        section(
            &p,
            "[[legs]]",
            &[
                ("kind", "\"RUS\""),
                ("base", "[0.45, -0.12, 0.0]"),
                ("platform", "[0.2, -0.2, 0.0]"),
                ("axis", "[0.26, 0.97, 0.0]"),
                ("crank_zero", "[1.0, 0.0, 0.0]"),
                ("crank_length", "0.15"),
                ("rod_length", "0.5"),
                ("branch", "1"),
            ],
        ),
        section(
            &format!("{p}.crank"),
            "[legs.crank]",
            &[("mass", "0.2"), ("com", "0.07"), ("inertia", LEG_INERTIA)],
        ),
        section(
            &format!("{p}.rod"),
            "[legs.rod]",
            &[("mass", "0.1"), ("com", "0.25"), ("inertia", LEG_INERTIA)],
        ),
    ]
}

/// The sections of a valid PUS leg number `n`.
fn pus_leg(n: usize) -> Vec<Section> {
    let p = format!("legs[{n}]");
    vec![
        section(
            &p,
            "[[legs]]",
            &[
                ("kind", "\"PUS\""),
                ("base", "[0.45, -0.12, 0.0]"),
                ("platform", "[0.2, -0.2, 0.0]"),
                ("rail", "[0.0, 0.0, 1.0]"),
                ("u_axis", "[0.26, 0.97, 0.0]"),
                ("rod_length", "0.5"),
                ("branch", "-1"),
            ],
        ),
        section(&format!("{p}.slider"), "[legs.slider]", &[("mass", "0.3")]),
        section(
            &format!("{p}.rod"),
            "[legs.rod]",
            &[("mass", "0.1"), ("com", "0.25"), ("inertia", LEG_INERTIA)],
        ),
    ]
}

fn leg_number(path: &str) -> Option<usize> {
    let rest = path.strip_prefix("legs[")?;
    rest[..rest.find(']')?].parse().ok()
}

impl Doc {
    /// A valid 6-UPS robot with every optional key present somewhere.
    fn base() -> Doc {
        let mut sections = vec![
            section(
                "",
                "",
                &[("name", "\"validation\""), ("gravity", "[0.0, 0.0, -9.81]")],
            ),
            section(
                "platform",
                "[platform]",
                &[
                    ("mass", "1.5"),
                    ("com", "[0.0, 0.0, 0.02]"),
                    (
                        "inertia",
                        "[[0.010, 0.0, 0.0], [0.0, 0.010, 0.0], [0.0, 0.0, 0.018]]",
                    ),
                ],
            ),
            section(
                "payload",
                "[payload]",
                &[
                    ("mass", "2.0"),
                    ("com", "[0.0, 0.0, 0.05]"),
                    ("inertia", "[[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]"),
                ],
            ),
            section(
                "wrench",
                "[wrench]",
                &[
                    ("force", "[0.0, 0.0, -5.0]"),
                    ("at", "[0.0, 0.0, 0.1]"),
                    ("moment", "[0.0, 0.0, 0.0]"),
                ],
            ),
        ];
        for n in 1..=6 {
            sections.extend(ups_leg(n));
        }
        Doc { sections }
    }

    fn find(&mut self, path: &str) -> &mut Section {
        self.sections
            .iter_mut()
            .find(|s| s.path == path)
            .unwrap_or_else(|| panic!("the base file has no section `{path}`"))
    }

    /// Sets `key` of section `path` to the TOML text `value` (added if absent).
    fn set(mut self, path: &str, key: &str, value: &str) -> Doc {
        let s = self.find(path);
        match s.keys.iter_mut().find(|(k, _)| k == key) {
            Some(kv) => kv.1 = value.to_string(),
            None => s.keys.push((key.to_string(), value.to_string())),
        }
        self
    }

    /// Removes `key` from section `path`.
    fn remove(mut self, path: &str, key: &str) -> Doc {
        let s = self.find(path);
        let before = s.keys.len();
        s.keys.retain(|(k, _)| k != key);
        assert!(s.keys.len() < before, "`{path}` has no key `{key}`");
        self
    }

    /// Renames `key` of section `path` (a typo), keeping its value.
    fn rename(mut self, path: &str, key: &str, to: &str) -> Doc {
        let s = self.find(path);
        let kv = s
            .keys
            .iter_mut()
            .find(|(k, _)| k == key)
            .expect("key present");
        kv.0 = to.to_string();
        self
    }

    /// Drops section `path` and, for a leg, its bodies.
    fn drop_section(mut self, path: &str) -> Doc {
        let before = self.sections.len();
        let prefix = format!("{path}.");
        self.sections
            .retain(|s| s.path != path && !s.path.starts_with(&prefix));
        assert!(self.sections.len() < before, "no section `{path}`");
        self
    }

    /// Keeps only the first `n` legs, or adds UPS legs up to `n`.
    fn legs(mut self, n: usize) -> Doc {
        self.sections
            .retain(|s| leg_number(&s.path).is_none_or(|k| k <= n));
        for k in 7..=n {
            let mut extra = ups_leg(1 + (k - 1) % 6);
            for s in &mut extra {
                let tail = s.path.split_once('.').map(|(_, t)| t.to_string());
                s.path = match tail {
                    Some(t) => format!("legs[{k}].{t}"),
                    None => format!("legs[{k}]"),
                };
            }
            self.sections.extend(extra);
        }
        self
    }

    /// Replaces leg `n` by another leg's sections.
    fn replace_leg(self, n: usize, leg: Vec<Section>) -> Doc {
        let mut doc = self.drop_section(&format!("legs[{n}]"));
        let at = doc
            .sections
            .iter()
            .position(|s| leg_number(&s.path).is_some_and(|k| k > n))
            .unwrap_or(doc.sections.len());
        doc.sections.splice(at..at, leg);
        doc
    }

    fn text(&self) -> String {
        let mut out = String::new();
        for s in &self.sections {
            if !s.header.is_empty() {
                out.push_str(&format!("\n{}\n", s.header));
            }
            for (k, v) in &s.keys {
                out.push_str(&format!("{k} = {v}\n"));
            }
        }
        out
    }
}

fn parse(text: &str) -> Result<Robot, String> {
    Robot::from_toml_str(text, Path::new("bad.toml")).map_err(|e| e.to_string())
}

/// `doc` is refused with a message `bad.toml: `{field}`: ...{word}...`.
#[track_caller]
fn refused(doc: Doc, field: &str, word: &str) {
    refused_text(&doc.text(), field, word);
}

#[track_caller]
fn refused_text(text: &str, field: &str, word: &str) {
    let message = match parse(text) {
        Ok(_) => panic!("accepted a bad file (expected `{field}`: {word}):\n{text}"),
        Err(m) => m,
    };
    let head = format!("bad.toml: `{field}`: ");
    assert!(
        message.starts_with(&head),
        "message should start with {head:?}, got: {message}\nfile:\n{text}"
    );
    assert!(
        message.contains(word),
        "message should mention {word:?}, got: {message}"
    );
}

#[test]
fn the_base_file_and_the_shipped_robots_parse() {
    let robot = parse(&Doc::base().text()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(robot.name, "validation");
    assert_eq!(robot.legs.len(), 6);
    assert!(robot.payload.is_some());
    for name in ["seed.toml", "tsai2000.toml"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("workloads/robots")
            .join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        Robot::from_toml_str(&text, &path).unwrap_or_else(|e| panic!("{e}"));
    }
    // Mixed leg kinds, optional keys left out, integers for floats.
    let mixed = Doc::base()
        .replace_leg(2, rus_leg(2))
        .replace_leg(5, pus_leg(5))
        .remove("", "gravity")
        .drop_section("payload")
        .drop_section("wrench")
        .set("platform", "mass", "2");
    let robot = parse(&mixed.text()).unwrap_or_else(|e| panic!("{e}\n{}", mixed.text()));
    assert_eq!(robot.legs[1].kind.name(), "RUS");
    assert_eq!(robot.legs[4].kind.name(), "PUS");
    assert_eq!(robot.platform.mass, 2.0);
    assert_eq!(robot.gravity, nalgebra::Vector3::new(0.0, 0.0, -9.81));
    // A leg body may have no inertia about the leg axis (semi-definite).
    let thin = Doc::base().set(
        "legs[4].rod",
        "inertia",
        "[[1e-4, 0.0, 0.0], [0.0, 1e-4, 0.0], [0.0, 0.0, 0.0]]",
    );
    parse(&thin.text()).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn not_toml() {
    let message = parse("name = \"x\"\n[platform\nmass = = 1\n").unwrap_err();
    assert!(
        message.starts_with("bad.toml: not a valid TOML file"),
        "{message}"
    );
    let message = parse("this is not a robot file at all").unwrap_err();
    assert!(
        message.contains("bad.toml") && message.contains("TOML"),
        "{message}"
    );
}

#[test]
fn missing_tables() {
    refused(Doc::base().drop_section("platform"), "platform", "missing");
    refused(Doc::base().legs(0), "legs", "missing");
    refused(
        Doc::base().drop_section("legs[2].cylinder"),
        "legs[2].cylinder",
        "missing",
    );
    refused(
        Doc::base().drop_section("legs[6].rod"),
        "legs[6].rod",
        "missing",
    );
    refused(
        Doc::base().remove("legs[1]", "kind"),
        "legs[1].kind",
        "missing",
    );
    refused(
        Doc::base().remove("legs[3]", "u_axis"),
        "legs[3].u_axis",
        "missing",
    );
    refused(
        Doc::base().remove("platform", "inertia"),
        "platform.inertia",
        "missing",
    );
    refused(
        Doc::base().remove("legs[5].rod", "com"),
        "legs[5].rod.com",
        "missing",
    );
}

#[test]
fn wrong_leg_count() {
    refused(Doc::base().legs(5), "legs", "found 5");
    refused(Doc::base().legs(7), "legs", "found 7");
    refused(Doc::base().legs(1), "legs", "exactly 6");
    refused(
        Doc::base().legs(0).set("", "legs", "3"),
        "legs",
        "array of tables",
    );
}

#[test]
fn unknown_keys() {
    refused(Doc::base().set("", "nmae", "\"x\""), "nmae", "unknown key");
    refused(
        Doc::base().set("platform", "masss", "1.0"),
        "platform.masss",
        "unknown key",
    );
    refused(
        Doc::base().set("payload", "comm", "[0.0, 0.0, 0.0]"),
        "payload.comm",
        "unknown key",
    );
    refused(
        Doc::base().set("wrench", "forse", "[0.0, 0.0, 1.0]"),
        "wrench.forse",
        "unknown key",
    );
    refused(
        Doc::base().set("legs[2]", "u_axiss", "[0.0, 0.0, 1.0]"),
        "legs[2].u_axiss",
        "unknown key",
    );
    refused(
        Doc::base().set("legs[4].cylinder", "masss", "0.1"),
        "legs[4].cylinder.masss",
        "unknown key",
    );
    refused(
        Doc::base().set("legs[6].rod", "colour", "\"red\""),
        "legs[6].rod.colour",
        "unknown key",
    );
    // A key of another leg kind is unknown to this one.
    refused(
        Doc::base().set("legs[3]", "rail", "[0.0, 0.0, 1.0]"),
        "legs[3].rail",
        "unknown key",
    );
    refused(
        Doc::base()
            .replace_leg(5, pus_leg(5))
            .set("legs[5].slider", "com", "0.1"),
        "legs[5].slider.com",
        "unknown key",
    );
}

#[test]
fn typos_of_required_keys() {
    // A mistyped required key is first of all missing under its right name.
    refused(
        Doc::base().rename("platform", "mass", "masss"),
        "platform.mass",
        "missing",
    );
    refused(
        Doc::base().rename("legs[4].cylinder", "mass", "masss"),
        "legs[4].cylinder.mass",
        "missing",
    );
}

#[test]
fn masses_must_be_positive_and_finite() {
    for (value, word) in [
        ("0.0", "must be positive"),
        ("0", "must be positive"),
        ("-1.0", "must be positive"),
        ("nan", "must be finite"),
        ("inf", "must be finite"),
        ("-inf", "must be finite"),
    ] {
        refused(
            Doc::base().set("platform", "mass", value),
            "platform.mass",
            word,
        );
        refused(
            Doc::base().set("payload", "mass", value),
            "payload.mass",
            word,
        );
        refused(
            Doc::base().set("legs[5].rod", "mass", value),
            "legs[5].rod.mass",
            word,
        );
        refused(
            Doc::base().set("legs[2].cylinder", "mass", value),
            "legs[2].cylinder.mass",
            word,
        );
        let pus = Doc::base().replace_leg(3, pus_leg(3));
        refused(
            pus.set("legs[3].slider", "mass", value),
            "legs[3].slider.mass",
            word,
        );
    }
}

#[test]
fn vectors_must_be_three_finite_numbers() {
    refused(
        Doc::base().set("legs[2]", "base", "[0.0, inf, 0.0]"),
        "legs[2].base[1]",
        "must be finite",
    );
    refused(
        Doc::base().set("legs[6]", "platform", "[nan, 0.1, 0.0]"),
        "legs[6].platform[0]",
        "must be finite",
    );
    refused(
        Doc::base().set("", "gravity", "[0.0, 0.0, -inf]"),
        "gravity[2]",
        "must be finite",
    );
    refused(
        Doc::base().set("platform", "com", "[0.0, 0.0]"),
        "platform.com",
        "expected 3 numbers, found 2",
    );
    refused(
        Doc::base().set("", "gravity", "[0.0, 0.0, -9.81, 0.0]"),
        "gravity",
        "expected 3 numbers, found 4",
    );
    refused(
        Doc::base().set("wrench", "at", "0.1"),
        "wrench.at",
        "expected an array of 3 numbers",
    );
    refused(
        Doc::base().set("legs[1]", "stroke", "[0.4]"),
        "legs[1].stroke",
        "expected 2 numbers, found 1",
    );
    refused(
        Doc::base().set(
            "platform",
            "inertia",
            "[[0.01, 0.0, 0.0], [0.0, 0.01], [0.0, 0.0, 0.02]]",
        ),
        "platform.inertia[1]",
        "expected 3 numbers, found 2",
    );
    refused(
        Doc::base().set(
            "platform",
            "inertia",
            "[[0.01, 0.0, 0.0], [0.0, 0.01, 0.0]]",
        ),
        "platform.inertia",
        "3x3 matrix",
    );
    refused(
        Doc::base().set(
            "legs[4].rod",
            "inertia",
            "[[1e-4, 0.0, 0.0], [0.0, 1e-4, 0.0], [nan, 0.0, 0.0]]",
        ),
        "legs[4].rod.inertia[2][0]",
        "must be finite",
    );
}

#[test]
fn inertias_must_be_physical() {
    refused(
        Doc::base().set(
            "platform",
            "inertia",
            "[[0.01, 0.001, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.018]]",
        ),
        "platform.inertia",
        "not symmetric",
    );
    refused(
        Doc::base().set(
            "platform",
            "inertia",
            "[[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.0]]",
        ),
        "platform.inertia",
        "not positive definite",
    );
    refused(
        Doc::base().set(
            "legs[3].rod",
            "inertia",
            "[[-1e-4, 0.0, 0.0], [0.0, -1e-4, 0.0], [0.0, 0.0, -1e-6]]",
        ),
        "legs[3].rod.inertia",
        "not positive semi-definite",
    );
    refused(
        Doc::base().set(
            "legs[3].cylinder",
            "inertia",
            "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]",
        ),
        "legs[3].cylinder.inertia",
        "triangle inequality",
    );
    refused(
        Doc::base().set(
            "payload",
            "inertia",
            "[[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, -0.01]]",
        ),
        "payload.inertia",
        "not positive semi-definite",
    );
    let rus = Doc::base().replace_leg(2, rus_leg(2));
    refused(
        rus.set(
            "legs[2].crank",
            "inertia",
            "[[1.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 1.0]]",
        ),
        "legs[2].crank.inertia",
        "triangle inequality",
    );
}

/// The triangle inequality holds with equality for a flat body and is
/// checked to 1e-9 relative.
#[test]
fn triangle_inequality_boundary() {
    let at = |zz: &str| {
        Doc::base().set(
            "legs[3].cylinder",
            "inertia",
            &format!("[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, {zz}]]"),
        )
    };
    parse(&at("2.0").text()).unwrap_or_else(|e| panic!("a flat plate is a rigid body: {e}"));
    parse(&at("2.0000000001").text()).unwrap_or_else(|e| panic!("within 1e-9: {e}"));
    refused(
        at("2.00001"),
        "legs[3].cylinder.inertia",
        "triangle inequality",
    );
}

#[test]
fn directions_must_not_be_zero() {
    refused(
        Doc::base().set("legs[6]", "u_axis", "[0.0, 0.0, 0.0]"),
        "legs[6].u_axis",
        "zero vector",
    );
    let pus = Doc::base().replace_leg(4, pus_leg(4));
    refused(
        pus.clone().set("legs[4]", "rail", "[0.0, 0.0, 0.0]"),
        "legs[4].rail",
        "zero vector",
    );
    refused(
        pus.set("legs[4]", "u_axis", "[0.0, 0.0, 0.0]"),
        "legs[4].u_axis",
        "zero vector",
    );
    let rus = Doc::base().replace_leg(1, rus_leg(1));
    refused(
        rus.clone().set("legs[1]", "axis", "[0.0, 0.0, 0.0]"),
        "legs[1].axis",
        "zero vector",
    );
    refused(
        rus.clone()
            .set("legs[1]", "crank_zero", "[0.52, 1.94, 0.0]"),
        "legs[1].crank_zero",
        "perpendicular",
    );
    refused(
        rus.clone().set("legs[1]", "crank_zero", "[0.0, 0.0, 0.0]"),
        "legs[1].crank_zero",
        "perpendicular",
    );
    refused(
        rus.clone().set("legs[1]", "u_axis", "[0.0, 0.0, 0.0]"),
        "legs[1].u_axis",
        "zero vector",
    );
    refused(
        rus.clone().set("legs[1]", "u_axis", "[0.0, 1.0]"),
        "legs[1].u_axis",
        "expected 3 numbers",
    );
    refused(
        rus.clone().set("legs[1]", "u_axis", "[0.0, 1.0, nan]"),
        "legs[1].u_axis[2]",
        "finite",
    );
    // Any other direction is a mechanism, along the crank included.
    for u_axis in ["[1.0, 0.0, 0.0]", "[0.0, 0.3, 2.0]", "[0.0, 0.0, -1.0]"] {
        parse(&rus.clone().set("legs[1]", "u_axis", u_axis).text())
            .unwrap_or_else(|e| panic!("u_axis = {u_axis}: {e}"));
    }
}

#[test]
fn stroke_and_limits() {
    refused(
        Doc::base().set("legs[1]", "stroke", "[0.9, 0.4]"),
        "legs[1].stroke",
        "min < max",
    );
    refused(
        Doc::base().set("legs[1]", "stroke", "[0.5, 0.5]"),
        "legs[1].stroke",
        "min < max",
    );
    refused(
        Doc::base().set("legs[1]", "force_limit", "0.0"),
        "legs[1].force_limit",
        "must be positive",
    );
    refused(
        Doc::base().set("legs[1]", "viscous", "-1.0"),
        "legs[1].viscous",
        "must not be negative",
    );
    refused(
        Doc::base().set("legs[1]", "coulomb", "-0.5"),
        "legs[1].coulomb",
        "must not be negative",
    );
}

#[test]
fn leg_kinds() {
    refused(
        Doc::base().set("legs[2]", "kind", "\"UPX\""),
        "legs[2].kind",
        "unknown leg kind `UPX`",
    );
    refused(
        Doc::base().set("legs[2]", "kind", "\"ups\""),
        "legs[2].kind",
        "unknown leg kind",
    );
    refused(
        Doc::base().set("legs[2]", "kind", "1"),
        "legs[2].kind",
        "expected a string",
    );
}

#[test]
fn branch_must_be_plus_or_minus_one() {
    for value in ["0", "2", "0.5", "-2"] {
        let rus = Doc::base().replace_leg(3, rus_leg(3));
        refused(
            rus.set("legs[3]", "branch", value),
            "legs[3].branch",
            "must be 1 or -1",
        );
        let pus = Doc::base().replace_leg(6, pus_leg(6));
        refused(
            pus.set("legs[6]", "branch", value),
            "legs[6].branch",
            "must be 1 or -1",
        );
    }
    let rus = Doc::base().replace_leg(3, rus_leg(3));
    parse(&rus.clone().set("legs[3]", "branch", "-1.0").text()).unwrap();
    refused(
        rus.set("legs[3]", "branch", "\"+1\""),
        "legs[3].branch",
        "expected a number",
    );
}

#[test]
fn lengths_must_be_positive() {
    let rus = Doc::base().replace_leg(2, rus_leg(2));
    refused(
        rus.clone().set("legs[2]", "crank_length", "0.0"),
        "legs[2].crank_length",
        "must be positive",
    );
    refused(
        rus.set("legs[2]", "rod_length", "-0.5"),
        "legs[2].rod_length",
        "must be positive",
    );
    let pus = Doc::base().replace_leg(2, pus_leg(2));
    refused(
        pus.set("legs[2]", "rod_length", "0"),
        "legs[2].rod_length",
        "must be positive",
    );
}

#[test]
fn wrong_types() {
    refused(
        Doc::base().set("platform", "mass", "\"1.5\""),
        "platform.mass",
        "expected a number, found a string",
    );
    refused(
        Doc::base().set("legs[1].rod", "com", "true"),
        "legs[1].rod.com",
        "expected a number, found a boolean",
    );
    refused(
        Doc::base().set("legs[1]", "base", "[0.483, \"-0.129\", 0.0]"),
        "legs[1].base[1]",
        "expected a number, found a string",
    );
    refused(
        Doc::base().set("", "name", "3"),
        "name",
        "expected a string",
    );
    refused(
        Doc::base()
            .set("", "platform", "1.5")
            .drop_section("platform"),
        "platform",
        "expected a table",
    );
}

#[test]
fn platform_points_all_at_the_origin() {
    let mut doc = Doc::base();
    for n in 1..=6 {
        doc = doc.set(&format!("legs[{n}]"), "platform", "[0.0, 0.0, 0.0]");
    }
    refused(doc, "legs", "platform origin");
}
