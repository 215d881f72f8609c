//! `pardyn check`: validate a robot file and say what it describes.

use std::path::PathBuf;
use std::process::ExitCode;

use pardyn::kinematics::robot_geometry;
use pardyn::math::Vec3;
use pardyn::{inverse_dynamics, State};

use super::load_robot;

/// Arguments of `pardyn check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Robot file (TOML).
    robot: PathBuf,
    /// Pose `x,y,z,roll,pitch,yaw` (m, rad) at which to print the static
    /// efforts; defaults to the file's `home`.
    #[arg(long, value_parser = parse_pose, allow_hyphen_values = true)]
    pose: Option<[f64; 6]>,
}

pub(crate) fn parse_pose(text: &str) -> Result<[f64; 6], String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{}` is not a number", v.trim()))
        })
        .collect::<Result<_, _>>()?;
    let pose: [f64; 6] = values.try_into().map_err(|v: Vec<f64>| {
        format!("expected 6 values x,y,z,roll,pitch,yaw, found {}", v.len())
    })?;
    if pose.iter().all(|x| x.is_finite()) {
        Ok(pose)
    } else {
        Err("every value must be finite".to_string())
    }
}

fn vector(v: &Vec3) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", v.x, v.y, v.z)
}

/// `pardyn check`.
pub fn run(args: CheckArgs) -> anyhow::Result<ExitCode> {
    let loaded = load_robot(&args.robot)?;
    let robot = &loaded.robot;
    println!(
        "{}: robot `{}` is valid (sha256 {})",
        args.robot.display(),
        robot.name,
        &pardyn::io::sha256_hex(loaded.text.as_bytes())[..16]
    );
    println!("  gravity    {} m/s^2", vector(&robot.gravity));
    if !robot.dof.is_full() {
        println!(
            "  dof        {} ({} actuators; the other coordinates stay at home)",
            robot.dof.names().join(", "),
            robot.dof.count()
        );
    }
    println!(
        "  platform   {:.4} kg, centre of mass {} m",
        robot.platform.mass,
        vector(&robot.platform.com)
    );
    match &robot.payload {
        Some(p) => println!(
            "  payload    {:.4} kg, centre of mass {} m",
            p.mass,
            vector(&p.com)
        ),
        None => println!("  payload    none"),
    }
    let w = &robot.wrench;
    if w.force.norm() > 0.0 || w.moment.norm() > 0.0 {
        println!(
            "  wrench     force {} N at {} m, moment {} N m",
            vector(&w.force),
            vector(&w.at),
            vector(&w.moment)
        );
    }
    println!(
        "  {:<4} {:<5} {:>9} {:<22} {:<22} {:>9}",
        "leg", "kind", "mass kg", "base m", "platform m", "limit"
    );
    for (i, leg) in robot.legs.iter().enumerate() {
        let base = match leg.kind {
            pardyn::model::LegKind::Ups { base, .. }
            | pardyn::model::LegKind::Rus { base, .. }
            | pardyn::model::LegKind::Pus { base, .. } => base,
        };
        let unit = leg.kind.actuator().effort_unit();
        let limit = leg
            .force_limit
            .map_or("-".to_string(), |f| format!("{f} {unit}"));
        println!(
            "  {:<4} {:<5} {:>9.4} {:<22} {:<22} {:>9}",
            i + 1,
            leg.kind.name(),
            leg.mass,
            vector(&base),
            vector(&leg.platform_point),
            limit
        );
    }
    let Some(pose) = args.pose.or(robot.home) else {
        println!("  (no --pose and no `home` in the file: no static efforts shown)");
        return Ok(ExitCode::SUCCESS);
    };
    let state = State::at_rest(
        Vec3::new(pose[0], pose[1], pose[2]),
        Vec3::new(pose[3], pose[4], pose[5]),
    );
    let sample = inverse_dynamics(robot, &state);
    let condition = robot_geometry(robot, &state)
        .geometry
        .map_or(f64::NAN, |g| g.condition);
    println!(
        "static efforts at rest at pose {:?}: {} (Jacobian condition number {:.3})",
        pose, sample.status, condition
    );
    for (i, leg) in robot.legs.iter().enumerate() {
        let a = leg.kind.actuator();
        let stroke = leg.stroke.map_or(String::new(), |[lo, hi]| {
            format!(", stroke [{lo}, {hi}] {}", a.position_unit())
        });
        println!(
            "  tau_{} = {:>12.6} {:<3}  (q_{} = {:.6} {}{})",
            i + 1,
            sample.tau[i],
            a.effort_unit(),
            i + 1,
            sample.q[i],
            a.position_unit(),
            stroke
        );
    }
    Ok(ExitCode::SUCCESS)
}
