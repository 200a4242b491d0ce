//! `railbridge contact` — wheel–rail contact: geometry tables and equivalent
//! conicity, single FASTSIM patches, Manchester-benchmark-form sweeps.
//!
//! The numerics and the contact rules (flange contact, the table's rows) are
//! in the `railbridge-contact` library; this file reads the case and profile
//! files (the case through `railbridge_schemas::params`, which names the key
//! that does not fit), turns every problem with them into an [`InputError`]
//! (exit code 2) and writes CSV, JSON and plots.

use super::chart::{Series, line_chart};
use crate::input::{InputError, resolve_relative};
use anyhow::Context;
use railbridge_contact::ContactError;
use railbridge_contact::config::{
    GridConfig, MaterialConfig, ProfileText, ProfilesConfig, Range, TableSettings,
};
use railbridge_contact::conicity::equivalent_conicity;
use railbridge_contact::fastsim::{Creepages, PatchInput, TractionBound};
use railbridge_contact::geometry::{GeometryTable, ProfilePair, Side, TableConfig};
use railbridge_contact::hertz::Material;
use railbridge_contact::kalker;
use railbridge_contact::profile::{Profile, ProfileKind};
use railbridge_contact::tangential::{self, TangentialLawName};
use railbridge_contact::wheel::{
    ContactParameters, ContactPoints, PrescribedLoadResult, evaluate_prescribed_load,
    evaluate_prescribed_load_two_point,
};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use std::io::Write;
use std::path::{Path, PathBuf};

const CONVENTIONS: &str = "\
Conventions: track axes x forward, y to the LEFT, z up; a positive lateral shift moves the \
wheelset to the left (towards the left rail, so the left wheel approaches flange contact). \
Rolling radius difference = r_left - r_right. Contact angles are positive when the contact \
normal leans towards the track centre (flange contact: large angle). Profile coordinates \
(`contact_lateral_*`) are each wheel's/rail's own canonical profile coordinate: origin at the \
wheel's taping line / the rail's highest point, positive towards the field side, the same for \
both wheels (the left pair is the mirror image). Forces are on the WHEEL from the rail.";

/// Arguments of `railbridge contact`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Wheel–rail contact: geometry tables and conicity, single patches, benchmark sweeps",
    long_about = "Wheel–rail contact (section 3.3 of the seed paper): contact geometry from \
real wheel and rail profiles (SIMPACK .prw/.prr or CSV y_mm,z_mm), Hertz normal contact and \
Kalker's FASTSIM for the tangential forces.\n\n\
  railbridge contact table CASE.toml --out DIR   contact geometry table + equivalent conicity\n\
  railbridge contact patch CASE.toml             one contact patch -> JSON forces on stdout\n\
  railbridge contact sweep CASE.toml --out DIR   Manchester-benchmark-form sweep\n\n\
Example cases: cases/contact-table.toml, cases/contact-patch.toml, cases/contact-sweep.toml."
)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, clap::Subcommand)]
enum Command {
    /// Contact geometry table against the wheelset lateral shift, and equivalent conicity.
    #[command(
        long_about = "Builds the contact geometry lookup table of a wheel/rail profile \
pair against the wheelset's lateral shift (rigid wheelset, roll solved so both wheels touch) \
and the equivalent conicity by the EN 15302 harmonic linearisation for amplitudes 1-6 mm.\n\n\
The case file needs a [profiles] table:\n\
  wheel = \"profiles/MBench_S1002_v3.prw\"   # path relative to the case file (.prw/.prr/.csv)\n\
  rail = \"profiles/MBench_UIC60_v3.prr\"\n\
  rail_cant_rad = 0.0        # 0.025 for 1:40, 0.05 for 1:20; 0 if the file is already canted\n\
  gauge_mm = 1435.0          # measured gauge_depth_mm (default 14) below the rail top\n\
  flange_back_mm = 1360.0\n\
  wheel_radius_mm = 460.0    # nominal rolling radius at the wheel profile origin\n\
  # flange_back_position_mm = -70.0   # flange back in wheel-profile coordinates (S1002: -70)\n\
and optionally\n\
  [table] lateral_shift_mm = { from = -12.0, to = 12.0, step = 0.1 }, roll = \"free\"|\"zero\",\n\
          two_point_gap_mm = 0.1, jump_mm = 2.0, flange_angle_rad = 0.35\n\
  [conicity] amplitudes_mm = [1, 2, 3, 4, 5, 6]\n\n\
Writes DIR/contact_table.csv (lateral_shift_mm, rolling_radius_difference_mm, \
contact_angle_left_rad, contact_angle_right_rad, contact_lateral_left_mm, \
contact_lateral_right_mm [contact point on each WHEEL profile], roll_angle_rad), \
DIR/contact_table_details.csv (everything: rail contact points, radii, curvatures, \
secondary points, two-point flags), DIR/conicity.csv (amplitude_mm, equivalent_conicity), \
DIR/summary.json (flange-contact onset, contact jumps, two-point ranges) and plots \
(rolling_radius_difference, contact_angles, contact_points, conicity; SVG and PNG).\n\n\
The flange-contact onset of a wheel is the first shift, going outwards, where its contact \
angle reaches flange_angle_rad; a jump is a move of the wheel contact point by more than \
jump_mm between rows; two-point contact is a second gap minimum within two_point_gap_mm."
    )]
    Table(TableArgs),
    /// One FASTSIM contact patch; prints JSON with fx_n, fy_n, mz_n_m.
    #[command(
        long_about = "Solves one contact patch with FASTSIM and prints JSON on standard \
output: fx_n, fy_n, mz_n_m (forces/moment on the wheel in the contact frame, x rolling \
direction), plus fy_over_mu_n, slip_fraction and Kalker's linear-theory values.\n\n\
Case file:\n\
  [patch]\n\
  semi_axis_a_mm = 8.0           # rolling direction\n\
  semi_axis_b_mm = 4.0\n\
  normal_force_n = 82000.0\n\
  shear_modulus_pa = 82.0e9\n\
  poisson_ratio = 0.28\n\
  friction = 0.3\n\
  creepage = { longitudinal = 0.0, lateral = -0.000625, spin_per_m = 0.625 }\n\
  grid = { strips = 40, elements = 40 }\n\
  traction_bound = \"elliptic\"    # or \"parabolic\"\n\
  tangential_law = \"fastsim\"     # optional; or \"polach\" (Polach), \"exact\" (Kalker exact theory, 16 x 16)\n\n\
Creepages follow eq. (8): (wheel - rail velocity)/V; spin in 1/m."
    )]
    Patch(PatchArgs),
    /// Manchester-benchmark-form sweep of lateral shifts and yaw angles.
    #[command(
        long_about = "Runs a series of prescribed wheelset lateral shifts and yaw angles \
(paired element by element: both ranges must have the same number of values), each with a \
vertical load per wheel, a speed and a friction coefficient, as in the Manchester contact \
benchmark. The wheelset rolls with spin V/r0; the normal force is set so the vertical \
component of the contact force on each wheel equals the load. The yaw moves each contact \
(the contact point leads the axle, the contact angle and rolling radius change) as found by \
a search of the yawed wheel on the profiles; the creepages follow from it.\n\n\
Case file: [profiles] as for `contact table`, and\n\
  [material] shear_modulus_pa = 82.0e9, poisson_ratio = 0.28, friction = 0.3\n\
  [sweep] vertical_load_per_wheel_n = 10000.0, speed_m_s = 2.0,\n\
          lateral_shift_mm = { from = 0.0, to = 10.0, step = 0.5 },\n\
          yaw_mrad = { from = 0.0, to = 24.0, step = 1.2 },\n\
          grid = { strips = 20, elements = 20 }   # optional FASTSIM grid\n\
          tangential_law = \"fastsim\"          # optional; or \"polach\", \"exact\"\n\
          contact_points = \"single\"             # optional: \"two_point\" appends two-point columns\n\n\
Writes DIR/contact_sweep.csv with lateral_shift_mm, yaw_mrad, wheel (left|right), \
contact_lateral_rail_mm, contact_lateral_wheel_mm, contact_angle_rad, rolling_radius_mm, \
semi_axis_a_mm, semi_axis_b_mm, normal_force_n, longitudinal_force_n, lateral_force_n \
(forces on the wheel in TRACK axes: x forward, y left), spin_moment_n_m (about the contact \
normal), max_pressure_pa; and DIR/summary.json.\n\n\
With contact_points = \"two_point\" each wheel is also evaluated with up to two contact points \
sharing the approach of one rigid wheel (the table's two gap minima; their vertical forces add \
up to the load) and these columns follow: two_point_points (points carrying load), \
two_point_longitudinal_force_n, two_point_lateral_force_n (the wheel's totals, track axes), then \
for the field-side point (field_, larger wheel-profile coordinate) and the gauge-side point \
(gauge_) each: contact_lateral_rail_mm, contact_lateral_wheel_mm, contact_angle_rad, \
normal_force_n, longitudinal_force_n, lateral_force_n, spin_moment_n_m (empty without such a \
point; a single point is field_ below the flange angle and gauge_ at or above it). The columns \
before them are the one-point result, unchanged."
    )]
    Sweep(SweepArgs),
}

/// `railbridge contact table`.
#[derive(Debug, clap::Args)]
struct TableArgs {
    /// The case file (TOML) with a [profiles] table.
    case: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Do not draw plots (CSV and JSON only).
    #[arg(long)]
    no_plots: bool,
}

/// `railbridge contact patch`.
#[derive(Debug, clap::Args)]
struct PatchArgs {
    /// The case file (TOML) with a [patch] table.
    case: PathBuf,
}

/// `railbridge contact sweep`.
#[derive(Debug, clap::Args)]
struct SweepArgs {
    /// The case file (TOML) with [profiles], [material] and [sweep] tables.
    case: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactCase {
    profiles: ProfilesConfig<PathBuf>,
    material: Option<MaterialConfig>,
    #[serde(default)]
    table: TableSettings,
    conicity: Option<ConicityCase>,
    sweep: Option<SweepCase>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConicityCase {
    amplitudes_mm: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepCase {
    vertical_load_per_wheel_n: f64,
    speed_m_s: f64,
    lateral_shift_mm: Range,
    yaw_mrad: Range,
    #[serde(default)]
    grid: GridConfig,
    #[serde(default)]
    traction_bound: TractionBound,
    #[serde(default)]
    tangential_law: TangentialLawName,
    /// "single" (default) or "two_point": also evaluate each wheel with up
    /// to two contact points and append their columns.
    #[serde(default)]
    contact_points: ContactPoints,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PatchCase {
    patch: PatchTable,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PatchTable {
    semi_axis_a_mm: f64,
    semi_axis_b_mm: f64,
    normal_force_n: f64,
    shear_modulus_pa: f64,
    poisson_ratio: f64,
    friction: f64,
    creepage: Creepages,
    grid: GridConfig,
    #[serde(default)]
    traction_bound: TractionBound,
    #[serde(default)]
    tangential_law: TangentialLawName,
}

/// `railbridge validate` of a contact case: read and checked as `railbridge
/// contact` would, without building its table or evaluating its sweep (a
/// patch case is evaluated: one patch is cheap).
pub fn validate(path: &Path) -> anyhow::Result<()> {
    let table: toml::Table = read_case(path)?;
    if table.contains_key("patch") {
        evaluate_patch(path)?;
    } else if table.contains_key("sweep") {
        plan_sweep(path)?;
    } else {
        plan_table(path)?;
    }
    Ok(())
}

/// Runs `railbridge contact`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::Table(a) => run_table(a),
        Command::Patch(a) => run_patch(a),
        Command::Sweep(a) => run_sweep(a),
    }
}

/// Reads the case file `path` into `T`: the error names the file, the dotted
/// key and what was expected (or the line of malformed TOML).
fn read_case<T: DeserializeOwned>(path: &Path) -> Result<T, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(path, format!("cannot read the file: {e}")))?;
    railbridge_schemas::params::from_toml_str(&text)
        .map_err(|e| InputError::new(path, e.to_string()))
}

/// A library error about the case file → input error naming the file.
fn case_err(case: &Path, e: ContactError) -> InputError {
    InputError::new(case, e.to_string())
}

/// The values of range `key` of the case file.
fn expand(case: &Path, key: &str, r: Range) -> Result<Vec<f64>, InputError> {
    r.values(key).map_err(|e| case_err(case, e))
}

fn read_profile(
    case: &Path,
    key: &str,
    written: &Path,
    kind: ProfileKind,
) -> Result<Profile, InputError> {
    let path = resolve_relative(case, written);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        InputError::new(
            &path,
            format!(
                "cannot read the {kind} profile named by `{key}` in {}: {e}",
                case.display()
            ),
        )
    })?;
    ProfileText::new(path.display().to_string(), text)
        .parse_unnamed(kind)
        .map_err(|e| InputError::new(&path, e.to_string()))
}

fn build_pair(case: &Path, p: &ProfilesConfig<PathBuf>) -> Result<ProfilePair, InputError> {
    let wheel = read_profile(case, "profiles.wheel", &p.wheel, ProfileKind::Wheel)?;
    let rail = read_profile(case, "profiles.rail", &p.rail, ProfileKind::Rail)?;
    p.pair_of(&wheel, &rail).map_err(|e| case_err(case, e))
}

fn create_out(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating output directory {}", dir.display()))
}

/// A table case, read and checked (nothing built yet).
struct TablePlan {
    pair: ProfilePair,
    cfg: TableConfig,
    amplitudes: Vec<f64>,
}

fn plan_table(path: &Path) -> Result<TablePlan, InputError> {
    let case: ContactCase = read_case(path)?;
    let pair = build_pair(path, &case.profiles)?;
    let cfg = case.table.table_config().map_err(|e| case_err(path, e))?;
    let amplitudes: Vec<f64> = match &case.conicity {
        Some(c) => c.amplitudes_mm.clone(),
        None => (1..=6).map(|a| a as f64).collect(),
    };
    if amplitudes.iter().any(|a| !(a.is_finite() && *a > 0.0)) || amplitudes.is_empty() {
        return Err(InputError::key(
            path,
            "conicity.amplitudes_mm",
            "expected a list of amplitudes > 0",
        ));
    }
    let rows = cfg
        .row_count()
        .map_err(|e| InputError::new(path, format!("[table]: {e}")))?;
    let (lo, hi) = (cfg.shift(0), cfg.shift(rows - 1));
    let max_amp = amplitudes.iter().cloned().fold(0.0, f64::max) * 1e-3;
    if max_amp > hi + 1e-12 || -max_amp < lo - 1e-12 {
        return Err(InputError::key(
            path,
            "conicity.amplitudes_mm",
            format!(
                "amplitude {} mm exceeds the table range {:.2} to {:.2} mm (table.lateral_shift_mm)",
                max_amp * 1e3,
                lo * 1e3,
                hi * 1e3
            ),
        ));
    }
    Ok(TablePlan {
        pair,
        cfg,
        amplitudes,
    })
}

fn run_table(args: TableArgs) -> anyhow::Result<()> {
    let TablePlan {
        pair,
        cfg,
        amplitudes,
    } = plan_table(&args.case)?;
    let table = GeometryTable::build(&pair, cfg)
        .map_err(|e| InputError::new(&args.case, format!("[table]: {e}")))?;
    let (lo, hi) = table.range();
    create_out(&args.out)?;

    // contact_table.csv
    let path = args.out.join("contact_table.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    w.write_record([
        "lateral_shift_mm",
        "rolling_radius_difference_mm",
        "contact_angle_left_rad",
        "contact_angle_right_rad",
        "contact_lateral_left_mm",
        "contact_lateral_right_mm",
        "roll_angle_rad",
    ])?;
    for r in table.rows() {
        w.write_record(&[
            fmt(r.lateral_shift_m * 1e3),
            fmt(r.rolling_radius_difference() * 1e3),
            fmt(r.left.contact_angle_rad),
            fmt(r.right.contact_angle_rad),
            fmt(r.left.wheel_lateral_m * 1e3),
            fmt(r.right.wheel_lateral_m * 1e3),
            fmt(r.roll_rad),
        ])?;
    }
    w.flush()?;

    // contact_table_details.csv
    let path = args.out.join("contact_table_details.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    let mut header = vec![
        "lateral_shift_mm".to_string(),
        "roll_angle_rad".into(),
        "axle_height_mm".into(),
    ];
    for s in ["left", "right"] {
        for c in [
            "wheel_lateral_mm",
            "rail_lateral_mm",
            "track_y_mm",
            "track_z_mm",
            "rolling_radius_mm",
            "contact_angle_rad",
            "curvature_a_per_m",
            "curvature_b_per_m",
            "secondary_gap_mm",
            "secondary_wheel_lateral_mm",
            "two_point",
        ] {
            header.push(format!("{s}_{c}"));
        }
    }
    w.write_record(&header)?;
    for r in table.rows() {
        let mut rec = vec![
            fmt(r.lateral_shift_m * 1e3),
            fmt(r.roll_rad),
            fmt(r.axle_height_m * 1e3),
        ];
        for c in [&r.left, &r.right] {
            rec.extend([
                fmt(c.wheel_lateral_m * 1e3),
                fmt(c.rail_lateral_m * 1e3),
                fmt(c.y_m * 1e3),
                fmt(c.z_m * 1e3),
                fmt(c.rolling_radius_m * 1e3),
                fmt(c.contact_angle_rad),
                fmt(c.curvature_a),
                fmt(c.curvature_b),
                c.secondary_gap_m.map(|g| fmt(g * 1e3)).unwrap_or_default(),
                c.secondary_wheel_lateral_m
                    .map(|g| fmt(g * 1e3))
                    .unwrap_or_default(),
                (c.two_point as u8).to_string(),
            ]);
        }
        w.write_record(&rec)?;
    }
    w.flush()?;

    // conicity.csv
    let path = args.out.join("conicity.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    w.write_record(["amplitude_mm", "equivalent_conicity"])?;
    let mut conicity = Vec::new();
    for &a in &amplitudes {
        let c = equivalent_conicity(&table, a * 1e-3)
            .map_err(|e| InputError::new(&args.case, e.to_string()))?;
        conicity.push((a, c));
        w.write_record(&[fmt(a), fmt(c)])?;
    }
    w.flush()?;

    // summary.json
    let onset_l = table.flange_onset(Side::Left);
    let onset_r = table.flange_onset(Side::Right);
    let jumps: Vec<serde_json::Value> = table
        .jumps()
        .iter()
        .map(|j| {
            serde_json::json!({
                "wheel": j.side.name(),
                "lateral_shift_from_mm": j.shift_from_m * 1e3,
                "lateral_shift_to_mm": j.shift_to_m * 1e3,
                "wheel_lateral_from_mm": j.wheel_lateral_from_m * 1e3,
                "wheel_lateral_to_mm": j.wheel_lateral_to_m * 1e3,
                "contact_angle_after_rad": j.contact_angle_to_rad,
            })
        })
        .collect();
    let two_point: Vec<serde_json::Value> = table
        .rows()
        .iter()
        .flat_map(|r| {
            [(Side::Left, &r.left), (Side::Right, &r.right)]
                .into_iter()
                .filter(|(_, c)| c.two_point)
                .map(move |(s, c)| {
                    serde_json::json!({
                        "lateral_shift_mm": r.lateral_shift_m * 1e3,
                        "wheel": s.name(),
                        "secondary_gap_mm": c.secondary_gap_m.unwrap_or(f64::NAN) * 1e3,
                        "secondary_wheel_lateral_mm": c.secondary_wheel_lateral_m.unwrap_or(f64::NAN) * 1e3,
                    })
                })
        })
        .collect();
    let summary = serde_json::json!({
        "case": args.case.display().to_string(),
        "rows": table.rows().len(),
        "lateral_shift_range_mm": [lo * 1e3, hi * 1e3],
        "flange_contact_onset_mm": { "left": onset_l.map(|v| v * 1e3), "right": onset_r.map(|v| v * 1e3) },
        "flange_angle_rad": table.config().flange_angle_rad,
        "contact_jumps": jumps,
        "two_point_contact": two_point,
        "equivalent_conicity": conicity.iter().map(|(a, c)| serde_json::json!({"amplitude_mm": a, "equivalent_conicity": c})).collect::<Vec<_>>(),
        "conventions": CONVENTIONS,
    });
    write_json(&args.out.join("summary.json"), &summary)?;

    let show = |v: Option<f64>| {
        v.map(|v| format!("{:+.1} mm", v * 1e3))
            .unwrap_or_else(|| "none in the table".into())
    };
    eprintln!(
        "contact table: {} rows, {:.1} to {:.1} mm; flange contact onset: left {}, right {}; {} contact jump(s); {} two-point row(s)",
        table.rows().len(),
        lo * 1e3,
        hi * 1e3,
        show(onset_l),
        show(onset_r),
        table.jumps().len(),
        table.two_point_rows().count()
    );
    for (a, c) in &conicity {
        eprintln!("  equivalent conicity at {a} mm: {c:.4}");
    }

    if !args.no_plots {
        let rows = table.rows();
        let pts = |f: &dyn Fn(&railbridge_contact::geometry::TableRow) -> f64| {
            rows.iter()
                .map(|r| (r.lateral_shift_m * 1e3, f(r)))
                .collect::<Vec<_>>()
        };
        line_chart(
            &args.out.join("rolling_radius_difference"),
            "Rolling radius difference",
            "lateral shift (mm)",
            "r_left - r_right (mm)",
            &[Series {
                label: "Δr".into(),
                points: pts(&|r| r.rolling_radius_difference() * 1e3),
            }],
        )?;
        line_chart(
            &args.out.join("contact_angles"),
            "Contact angles",
            "lateral shift (mm)",
            "contact angle (rad)",
            &[
                Series {
                    label: "left".into(),
                    points: pts(&|r| r.left.contact_angle_rad),
                },
                Series {
                    label: "right".into(),
                    points: pts(&|r| r.right.contact_angle_rad),
                },
            ],
        )?;
        line_chart(
            &args.out.join("contact_points"),
            "Contact point on the wheel profile",
            "lateral shift (mm)",
            "wheel profile y (mm, field side +)",
            &[
                Series {
                    label: "left".into(),
                    points: pts(&|r| r.left.wheel_lateral_m * 1e3),
                },
                Series {
                    label: "right".into(),
                    points: pts(&|r| r.right.wheel_lateral_m * 1e3),
                },
            ],
        )?;
        line_chart(
            &args.out.join("conicity"),
            "Equivalent conicity (EN 15302 harmonic)",
            "amplitude (mm)",
            "equivalent conicity",
            &[Series {
                label: "tan γe".into(),
                points: conicity.clone(),
            }],
        )?;
    }
    Ok(())
}

fn fmt(v: f64) -> String {
    format!("{v:.9e}")
        .parse::<f64>()
        .map(|x| x.to_string())
        .unwrap_or_else(|_| v.to_string())
}

fn write_json(path: &Path, v: &serde_json::Value) -> anyhow::Result<()> {
    let mut f =
        std::fs::File::create(path).with_context(|| format!("writing {}", path.display()))?;
    serde_json::to_writer_pretty(&mut f, v)?;
    writeln!(f)?;
    Ok(())
}

fn run_patch(args: PatchArgs) -> anyhow::Result<()> {
    let out = evaluate_patch(&args.case)?;
    // A closed stdout (e.g. piped into `head`) is not an error of the case.
    let _ = writeln!(std::io::stdout(), "{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// The patch case at `path`, evaluated (one FASTSIM patch: cheap).
fn evaluate_patch(path: &Path) -> Result<serde_json::Value, InputError> {
    let case: PatchCase = read_case(path)?;
    let p = &case.patch;
    // The library takes N = 0 (a wheel that lifts has no forces), but a patch
    // of given semi-axes without a load is a contradiction: its linear theory
    // would report creep forces of an unloaded contact.
    if p.normal_force_n == 0.0 {
        return Err(InputError::key(
            path,
            "patch.normal_force_n",
            "expected a normal force > 0 N: a patch with semi-axes carries a load (zero load has no patch)",
        ));
    }
    let material =
        Material::new(p.shear_modulus_pa, p.poisson_ratio).map_err(|e| case_err(path, e))?;
    let patch = PatchInput {
        a: p.semi_axis_a_mm * 1e-3,
        b: p.semi_axis_b_mm * 1e-3,
        normal_force: p.normal_force_n,
        material,
        friction: p.friction,
    };
    let creep = p.creepage;
    let law = p.tangential_law.config(p.grid.fastsim(p.traction_bound));
    let f = tangential::evaluate(&patch, &creep, &law).map_err(|e| case_err(path, mm_names(e)))?;
    let c =
        kalker::coefficients(patch.a, patch.b, p.poisson_ratio).map_err(|e| case_err(path, e))?;
    let lin = railbridge_contact::fastsim::linear_theory(&patch, &creep, &c);
    let mu_n = p.friction * p.normal_force_n;
    let out = serde_json::json!({
        "fx_n": f.fx,
        "fy_n": f.fy,
        "mz_n_m": f.mz,
        "fx_over_mu_n": if mu_n > 0.0 { f.fx / mu_n } else { 0.0 },
        "fy_over_mu_n": if mu_n > 0.0 { f.fy / mu_n } else { 0.0 },
        "slip_fraction": f.slip_fraction,
        "kalker": { "c11": c.c11, "c22": c.c22, "c23": c.c23, "c33": c.c33 },
        "linear_theory": { "fx_n": lin.fx, "fy_n": lin.fy, "mz_n_m": lin.mz },
    });
    Ok(out)
}

/// Renames library parameter names to the patch case's keys where they differ.
fn mm_names(e: ContactError) -> ContactError {
    match e {
        ContactError::Parameter {
            name,
            value,
            expected,
        } => {
            let (name, value) = match name.as_str() {
                "semi_axis_a" => ("patch.semi_axis_a_mm".to_string(), value * 1e3),
                "semi_axis_b" => ("patch.semi_axis_b_mm".to_string(), value * 1e3),
                n if n.starts_with("grid.") || n.starts_with("creepage.") => {
                    (format!("patch.{n}"), value)
                }
                n => (format!("patch.{n}"), value),
            };
            ContactError::Parameter {
                name,
                value,
                expected,
            }
        }
        e => e,
    }
}

/// A sweep case, read and checked (nothing evaluated yet).
struct SweepPlan {
    sweep: SweepCase,
    shifts: Vec<f64>,
    yaws: Vec<f64>,
    pair: ProfilePair,
    params: ContactParameters,
}

fn plan_sweep(path: &Path) -> Result<SweepPlan, InputError> {
    let case: ContactCase = read_case(path)?;
    let sweep = case.sweep.ok_or_else(|| {
        InputError::key(
            path,
            "sweep",
            "missing: `contact sweep` needs a [sweep] table",
        )
    })?;
    let m = case.material.as_ref().ok_or_else(|| {
        InputError::key(
            path,
            "material",
            "missing: `contact sweep` needs a [material] table",
        )
    })?;
    for (key, v, what) in [
        (
            "sweep.vertical_load_per_wheel_n",
            sweep.vertical_load_per_wheel_n,
            "a vertical load per wheel > 0 N",
        ),
        (
            "sweep.speed_m_s",
            sweep.speed_m_s,
            "a rolling speed > 0 m/s (the creepages are relative to it)",
        ),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(InputError::key(
                path,
                key,
                format!("expected {what}, got {v}"),
            ));
        }
    }
    let shifts = expand(path, "sweep.lateral_shift_mm", sweep.lateral_shift_mm)?;
    let yaws = expand(path, "sweep.yaw_mrad", sweep.yaw_mrad)?;
    if shifts.len() != yaws.len() {
        return Err(InputError::key(
            path,
            "sweep.yaw_mrad",
            format!(
                "shifts and yaw angles are paired element by element: lateral_shift_mm has {} values, yaw_mrad {}",
                shifts.len(),
                yaws.len()
            ),
        ));
    }
    let pair = build_pair(path, &case.profiles)?;
    sweep
        .grid
        .fastsim(sweep.traction_bound)
        .validate()
        .map_err(|e| case_err(path, e.in_section("sweep")))?;
    let mut params = m
        .parameters(0.0, sweep.grid, sweep.traction_bound)
        .map_err(|e| case_err(path, e))?;
    params.tangential = sweep
        .tangential_law
        .config(sweep.grid.fastsim(sweep.traction_bound));
    Ok(SweepPlan {
        sweep,
        shifts,
        yaws,
        pair,
        params,
    })
}

fn run_sweep(args: SweepArgs) -> anyhow::Result<()> {
    let SweepPlan {
        sweep,
        shifts,
        yaws,
        pair,
        params,
    } = plan_sweep(&args.case)?;
    let sweep = &sweep;
    create_out(&args.out)?;
    let path = args.out.join("contact_sweep.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    let header = [
        "lateral_shift_mm",
        "yaw_mrad",
        "wheel",
        "contact_lateral_rail_mm",
        "contact_lateral_wheel_mm",
        "contact_angle_rad",
        "rolling_radius_mm",
        "semi_axis_a_mm",
        "semi_axis_b_mm",
        "normal_force_n",
        "longitudinal_force_n",
        "lateral_force_n",
        "spin_moment_n_m",
        "max_pressure_pa",
    ];
    let two_point = sweep.contact_points == ContactPoints::TwoPoint;
    let mut header: Vec<String> = header.iter().map(|h| h.to_string()).collect();
    if two_point {
        header.extend(TWO_POINT_TOTALS.iter().map(|h| h.to_string()));
        for side in ["field", "gauge"] {
            header.extend(TWO_POINT_POINT.iter().map(|h| format!("{side}_{h}")));
        }
    }
    w.write_record(&header)?;
    // The sweep's rows are the default table's (free roll, its two-point
    // threshold) and flange contact is the default table's flange angle.
    let rules = TableConfig::default();
    let mut flange_onset: [Option<f64>; 2] = [None, None];
    let mut flags = Vec::new();
    for (&y_mm, &yaw_mrad) in shifts.iter().zip(&yaws) {
        let row = pair.row(y_mm * 1e-3, &rules).map_err(|e| {
            InputError::new(&args.case, format!("sweep.lateral_shift_mm = {y_mm}: {e}"))
        })?;
        for (k, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let r = evaluate_prescribed_load(
                &pair,
                &row,
                side,
                yaw_mrad * 1e-3,
                sweep.speed_m_s,
                sweep.vertical_load_per_wheel_n,
                &params,
            )
            .map_err(|e| InputError::new(&args.case, format!("[sweep]: {e}")))?;
            if rules.is_flange(r.contact.contact_angle_rad) && flange_onset[k].is_none() {
                flange_onset[k] = Some(y_mm);
            }
            if r.contact.two_point || r.conformal || r.kalker_clamped {
                flags.push(serde_json::json!({
                    "lateral_shift_mm": y_mm, "yaw_mrad": yaw_mrad, "wheel": side.name(),
                    "two_point": r.contact.two_point, "conformal_curvature_floor": r.conformal,
                    "kalker_ratio_clamped": r.kalker_clamped,
                }));
            }
            let mut record = vec![
                fmt(y_mm),
                fmt(yaw_mrad),
                side.name().to_string(),
                fmt(r.contact.rail_lateral_m * 1e3),
                fmt(r.contact.wheel_lateral_m * 1e3),
                fmt(r.contact.contact_angle_rad),
                fmt(r.contact.rolling_radius_m * 1e3),
                fmt(r.semi_axes_m[0] * 1e3),
                fmt(r.semi_axes_m[1] * 1e3),
                fmt(r.normal_force_n),
                fmt(r.force_track_n[0]),
                fmt(r.force_track_n[1]),
                fmt(r.spin_moment_n_m),
                fmt(r.max_pressure_pa),
            ];
            if two_point {
                let t = evaluate_prescribed_load_two_point(
                    &pair,
                    &row,
                    side,
                    yaw_mrad * 1e-3,
                    sweep.speed_m_s,
                    sweep.vertical_load_per_wheel_n,
                    &params,
                )
                .map_err(|e| InputError::new(&args.case, format!("[sweep]: {e}")))?;
                record.extend([
                    t.loaded().count().to_string(),
                    fmt(t.force_track_n[0]),
                    fmt(t.force_track_n[1]),
                ]);
                // The field-side and gauge-side points; a single point by its angle.
                let slots = match t.points {
                    [Some(p), None] if rules.is_flange(p.contact.contact_angle_rad) => {
                        [None, Some(p)]
                    }
                    points => points,
                };
                for p in slots {
                    record.extend(point_columns(p.as_ref()));
                }
            }
            w.write_record(&record)?;
        }
    }
    w.flush()?;
    let summary = serde_json::json!({
        "case": args.case.display().to_string(),
        "points": shifts.len(),
        "flange_contact_onset_mm": { "left": flange_onset[0], "right": flange_onset[1] },
        "flagged": flags,
        "conventions": CONVENTIONS,
    });
    write_json(&args.out.join("summary.json"), &summary)?;
    eprintln!(
        "contact sweep: {} positions; flange contact (angle >= {:.2} rad) from {} on the left wheel",
        shifts.len(),
        rules.flange_angle_rad,
        flange_onset[0]
            .map(|v| format!("{v} mm"))
            .unwrap_or_else(|| "no position".into())
    );
    Ok(())
}

/// The totals of a two-point sweep row (after the one-point columns).
const TWO_POINT_TOTALS: [&str; 3] = [
    "two_point_points",
    "two_point_longitudinal_force_n",
    "two_point_lateral_force_n",
];

/// The columns of each point of a two-point sweep row (prefixed `field_`, `gauge_`).
const TWO_POINT_POINT: [&str; 7] = [
    "contact_lateral_rail_mm",
    "contact_lateral_wheel_mm",
    "contact_angle_rad",
    "normal_force_n",
    "longitudinal_force_n",
    "lateral_force_n",
    "spin_moment_n_m",
];

/// The [`TWO_POINT_POINT`] columns of one point, empty without it.
fn point_columns(p: Option<&PrescribedLoadResult>) -> Vec<String> {
    match p {
        Some(p) => vec![
            fmt(p.contact.rail_lateral_m * 1e3),
            fmt(p.contact.wheel_lateral_m * 1e3),
            fmt(p.contact.contact_angle_rad),
            fmt(p.normal_force_n),
            fmt(p.force_track_n[0]),
            fmt(p.force_track_n[1]),
            fmt(p.spin_moment_n_m),
        ],
        None => vec![String::new(); TWO_POINT_POINT.len()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::is_input_error;

    fn profiles_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/profiles")
    }

    fn write_case(dir: &Path, name: &str, body: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        p
    }

    fn profiles_block(wheel: &Path, rail: &Path, gauge: f64) -> String {
        format!(
            "[profiles]\nwheel = {:?}\nrail = {:?}\nrail_cant_rad = 0.0\ngauge_mm = {gauge}\nflange_back_mm = 1360.0\nwheel_radius_mm = 460.0\n",
            wheel.display().to_string(),
            rail.display().to_string()
        )
    }

    fn run_table_case(case: &Path, out: &Path) -> anyhow::Result<()> {
        run_table(TableArgs {
            case: case.to_path_buf(),
            out: out.to_path_buf(),
            no_plots: true,
        })
    }

    #[test]
    fn table_and_conicity_outputs() {
        let dir = tempfile::tempdir().unwrap();
        let body = profiles_block(
            &profiles_dir().join("MBench_S1002_v3.prw"),
            &profiles_dir().join("MBench_UIC60_v3.prr"),
            1435.0,
        ) + "[table]\nlateral_shift_mm = { from = -8.0, to = 8.0, step = 0.5 }\n";
        let case = write_case(dir.path(), "t.toml", &body);
        let out = dir.path().join("out");
        run_table_case(&case, &out).unwrap();
        let t = std::fs::read_to_string(out.join("contact_table.csv")).unwrap();
        assert!(t.starts_with("lateral_shift_mm,rolling_radius_difference_mm,contact_angle_left_rad,contact_angle_right_rad,contact_lateral_left_mm,contact_lateral_right_mm,roll_angle_rad\n"));
        assert_eq!(t.lines().count(), 34);
        let c = std::fs::read_to_string(out.join("conicity.csv")).unwrap();
        assert!(c.starts_with("amplitude_mm,equivalent_conicity\n"));
        assert_eq!(c.lines().count(), 7);
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert!(s["flange_contact_onset_mm"]["left"].as_f64().unwrap() > 4.0);
    }

    #[test]
    fn bad_inputs_are_input_errors_naming_file_and_point() {
        let dir = tempfile::tempdir().unwrap();
        let rail = profiles_dir().join("MBench_UIC60_v3.prr");
        // Non-monotone CSV wheel.
        let wheel = write_case(
            dir.path(),
            "w.csv",
            "y_mm,z_mm\n-30,10\n-20,2\n-25,1\n0,0\n30,-1\n",
        );
        let case = write_case(dir.path(), "a.toml", &profiles_block(&wheel, &rail, 1435.0));
        let e = run_table_case(&case, &dir.path().join("o")).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            is_input_error(&e) && msg.contains("w.csv") && msg.contains("point 3"),
            "{msg}"
        );
        // Missing file.
        let case = write_case(
            dir.path(),
            "b.toml",
            &profiles_block(&dir.path().join("nope.prw"), &rail, 1435.0),
        );
        let e = run_table_case(&case, &dir.path().join("o")).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            is_input_error(&e) && msg.contains("nope.prw") && msg.contains("profiles.wheel"),
            "{msg}"
        );
        // Impossible gauge.
        let wheel = profiles_dir().join("MBench_S1002_v3.prw");
        let case = write_case(dir.path(), "c.toml", &profiles_block(&wheel, &rail, 1200.0));
        let e = run_table_case(&case, &dir.path().join("o")).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            is_input_error(&e) && msg.contains("c.toml") && msg.contains("gauge_mm"),
            "{msg}"
        );
        // Unknown key.
        let case = write_case(
            dir.path(),
            "d.toml",
            &(profiles_block(&wheel, &rail, 1435.0) + "spam = 1\n"),
        );
        let e = run_table_case(&case, &dir.path().join("o")).unwrap_err();
        assert!(is_input_error(&e) && format!("{e:#}").contains("spam"));
        // Bad patch grid.
        let case = write_case(
            dir.path(),
            "p.toml",
            "[patch]\nsemi_axis_a_mm = 8.0\nsemi_axis_b_mm = 4.0\nnormal_force_n = 82000.0\nshear_modulus_pa = 82.0e9\npoisson_ratio = 0.28\nfriction = 0.3\ncreepage = { longitudinal = 0.0, lateral = -0.000625, spin_per_m = 0.625 }\ngrid = { strips = 0, elements = 40 }\n",
        );
        let e = run_patch(PatchArgs { case }).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            is_input_error(&e) && msg.contains("patch.grid.strips"),
            "{msg}"
        );
    }

    // A patch with semi-axes but no load is refused (exit 2): the linear
    // theory would otherwise report −16 494 N of lateral force for an
    // unloaded contact.
    #[test]
    fn a_patch_without_load_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let case = write_case(
            dir.path(),
            "zero.toml",
            "[patch]\nsemi_axis_a_mm = 8.0\nsemi_axis_b_mm = 4.0\nnormal_force_n = 0.0\nshear_modulus_pa = 82.0e9\npoisson_ratio = 0.28\nfriction = 0.3\ncreepage = { longitudinal = 0.0, lateral = -0.000625, spin_per_m = 0.625 }\ngrid = { strips = 40, elements = 40 }\n",
        );
        let e = run_patch(PatchArgs { case }).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            is_input_error(&e) && msg.contains("zero.toml") && msg.contains("patch.normal_force_n"),
            "{msg}"
        );
    }

    #[test]
    fn sweep_writes_both_wheels() {
        let dir = tempfile::tempdir().unwrap();
        let body = profiles_block(
            &profiles_dir().join("MBench_S1002_v3.prw"),
            &profiles_dir().join("MBench_UIC60_v3.prr"),
            1435.0,
        ) + "[material]\nshear_modulus_pa = 82.0e9\npoisson_ratio = 0.28\nfriction = 0.3\n\
               [sweep]\nvertical_load_per_wheel_n = 10000.0\nspeed_m_s = 2.0\n\
               lateral_shift_mm = { from = 0.0, to = 8.0, step = 4.0 }\nyaw_mrad = { from = 0.0, to = 24.0, step = 12.0 }\n";
        let case = write_case(dir.path(), "s.toml", &body);
        let out = dir.path().join("out");
        run_sweep(SweepArgs {
            case,
            out: out.clone(),
        })
        .unwrap();
        let t = std::fs::read_to_string(out.join("contact_sweep.csv")).unwrap();
        assert_eq!(t.lines().count(), 7);
        // Sanity: with N cos γ + σ T_y sin γ = 10 kN, N is of the order of the load.
        let mut rdr = csv::Reader::from_reader(t.as_bytes());
        for rec in rdr.records() {
            let rec = rec.unwrap();
            let n: f64 = rec[9].parse().unwrap();
            assert!(n >= 10000.0 * 0.5, "{rec:?}");
        }
        // Two points: the same one-point columns, then the two-point ones.
        let case = write_case(
            dir.path(),
            "s2.toml",
            &(body.clone() + "contact_points = \"two_point\"\n"),
        );
        let out2 = dir.path().join("out2");
        run_sweep(SweepArgs {
            case,
            out: out2.clone(),
        })
        .unwrap();
        let t2 = std::fs::read_to_string(out2.join("contact_sweep.csv")).unwrap();
        let mut r1 = csv::Reader::from_reader(t.as_bytes());
        let mut r2 = csv::Reader::from_reader(t2.as_bytes());
        let h1 = r1.headers().unwrap().clone();
        let h2 = r2.headers().unwrap().clone();
        assert_eq!(h2.len(), h1.len() + 3 + 2 * 7);
        assert_eq!(
            &h2.iter().take(h1.len()).collect::<Vec<_>>(),
            &h1.iter().collect::<Vec<_>>()
        );
        assert_eq!(&h2[h1.len()], "two_point_points");
        assert_eq!(&h2[h1.len() + 3], "field_contact_lateral_rail_mm");
        for (a, b) in r1.records().zip(r2.records()) {
            let (a, b) = (a.unwrap(), b.unwrap());
            assert_eq!(
                &b.iter().take(a.len()).collect::<Vec<_>>(),
                &a.iter().collect::<Vec<_>>()
            );
            let points: usize = b[a.len()].parse().unwrap();
            assert!((1..=2).contains(&points), "{b:?}");
        }
    }
}
