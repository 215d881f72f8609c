//! `pardyn export-mjcf`: the robot as a MuJoCo model.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;

use pardyn::export::mjcf::{to_mjcf, MjcfOptions, DEFAULT_TIMESTEP};

use super::check::parse_pose;
use super::load_robot;

/// Arguments of `pardyn export-mjcf`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
The model: each leg a chain of bodies with its MDH chain's hinge and slide
joints (joint values = pardyn's joint variables, `leg{i}_q{j}`), the platform
a free body, each leg's loop closed by a `connect` equality at its S-joint,
a `motor` `tau_{i}` (gear 1, N or N m) on each actuated joint, the robot's
gravity, strokes as joint ranges, viscous and Coulomb friction as joint
damping and frictionloss. The external [wrench] is not part of the model (a
load, applied in MuJoCo through xfrc_applied). Details and the solver
settings: docs/mjcf.md.")]
pub struct ExportMjcfArgs {
    /// Robot file (TOML).
    robot: PathBuf,
    /// The MJCF file to write (XML).
    #[arg(long)]
    out: PathBuf,
    /// Pose `x,y,z,roll,pitch,yaw` (m, rad) the bodies are placed at
    /// (MuJoCo's qpos0); defaults to the file's `home`.
    #[arg(long, value_parser = parse_pose, allow_hyphen_values = true)]
    pose: Option<[f64; 6]>,
    /// MuJoCo's integration step, s (the equality constraints' time
    /// constant is four steps).
    #[arg(long, default_value_t = DEFAULT_TIMESTEP)]
    timestep: f64,
    /// No summary on stderr (a note about an unexported [wrench] is still shown).
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// `pardyn export-mjcf`.
pub fn run(args: ExportMjcfArgs) -> anyhow::Result<ExitCode> {
    let loaded = load_robot(&args.robot)?;
    let robot = &loaded.robot;
    let Some(pose) = args.pose.or(robot.home) else {
        anyhow::bail!(
            "{}: the robot file has no `home` pose and no --pose was given; the MJCF model is \
             built at a pose (add home = [x, y, z, roll, pitch, yaw] or pass --pose)",
            args.robot.display()
        );
    };
    let options = MjcfOptions {
        pose,
        timestep: args.timestep,
    };
    let xml = to_mjcf(robot, &options).with_context(|| format!("{}", args.robot.display()))?;
    write_atomically(&args.out, xml.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let wrench = &robot.wrench;
    if wrench.force.norm() > 0.0 || wrench.moment.norm() > 0.0 {
        eprintln!(
            "{}: note: the robot's [wrench] is a load, not part of the MuJoCo model; apply it \
             through xfrc_applied on `platform` (docs/mjcf.md)",
            args.robot.display()
        );
    }
    if !args.quiet {
        eprintln!(
            "{}: MuJoCo model of `{}` at pose {:?} written to {}",
            args.robot.display(),
            robot.name,
            pose,
            args.out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes `bytes` under a hidden temporary name beside `path`, synced, then
/// renames it into place: nothing incomplete under the final name.
fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    Ok(())
}
