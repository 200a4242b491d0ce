//! `railbridge bench scaling`: how the cost of a coupled case grows with the
//! number of cars, the bridge model and the time window.
//!
//! From a base — the case as it is (one car, its bridge integration,
//! `window_steps` = 1) — one factor at a time is varied: the cars (the
//! case's vehicle file repeated as a train, `[[vehicle.car]]` tables 26 m
//! apart), the bridge (`modal` with N modes, or `direct`: the whole FE
//! model), and `window_steps`. Each variant runs for `--seconds` of simulated
//! time in one placement, and one table row gives its coupling data, its
//! iterations and round trips per step, the wall time of its loop per
//! simulated second and its real-time factor (all read from its
//! `summary.json`), as markdown.
//!
//! A train needs its case written anew (`file` replaced by `car` tables):
//! the bench writes it beside the case, so that the case's relative paths
//! still hold, as a hidden file it removes when the run ends.

use super::bench::SummaryFigures;
use crate::input::InputError;
use crate::run::placement::PlacementMode;
use crate::run::{RunOptions, run};
use std::path::{Path, PathBuf};

/// Where `bench scaling` looks for the paper's case when `--case` is not given.
const DEFAULT_CASE: &str = "cases/viaduct-gust.toml";

/// Length of a car for the trains of the bench, m (the Manchester vehicle's
/// 25 m body with its gangway).
const CAR_SPACING_M: f64 = 26.0;

/// Arguments of `railbridge bench scaling`.
#[derive(Debug, clap::Args)]
pub struct ScalingArgs {
    /// The coupled case (default: `cases/viaduct-gust.toml` under the current directory).
    #[arg(long)]
    case: Option<PathBuf>,
    /// Simulated seconds of every run (`run.end_time_s`).
    #[arg(long, default_value_t = 1.0)]
    seconds: f64,
    /// Where the nodes run.
    #[arg(long, value_enum, default_value = "in-process")]
    placement: PlacementMode,
    /// Numbers of cars (the case's vehicle file repeated), comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1usize, 2, 8])]
    cars: Vec<usize>,
    /// Bridge models: numbers of modes, or `direct`, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = ["20".to_string(), "50".into(), "100".into(), "direct".into()])]
    bridge: Vec<String>,
    /// Window lengths (`coupling.window_steps`), comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1u32, 2, 4])]
    windows: Vec<u32>,
}

/// One variant of the case.
#[derive(Debug, Clone)]
struct Variant {
    cars: usize,
    bridge: String,
    window: u32,
}

impl Variant {
    fn bridge_value(&self) -> Result<String, String> {
        if self.bridge == "direct" {
            Ok("{ method = \"direct\" }".into())
        } else {
            match self.bridge.parse::<u32>() {
                Ok(n) if n >= 1 => Ok(format!("{{ method = \"modal\", modes = {n} }}")),
                _ => Err(format!(
                    "--bridge: expected a number of modes or `direct`, got `{}`",
                    self.bridge
                )),
            }
        }
    }
}

/// A case file written for a variant, removed when dropped.
struct WrittenCase(PathBuf);

impl Drop for WrittenCase {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The case with its single vehicle file repeated as a train of `cars` cars,
/// written beside it.
fn train_case(case: &Path, cars: usize) -> anyhow::Result<WrittenCase> {
    let text =
        std::fs::read_to_string(case).map_err(|e| anyhow::anyhow!("{}: {e}", case.display()))?;
    let mut root: toml::Table =
        toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", case.display()))?;
    let vehicle = root
        .get_mut("vehicle")
        .and_then(toml::Value::as_table_mut)
        .ok_or_else(|| InputError::new(case, "no [vehicle] section (--cars makes trains)"))?;
    let file = match vehicle.remove("file") {
        Some(toml::Value::String(f)) => f,
        _ => {
            return Err(InputError::key(
                case,
                "vehicle.file",
                "--cars repeats a single car's file, and the case names none",
            )
            .into());
        }
    };
    let train = (0..cars)
        .map(|i| {
            let mut car = toml::Table::new();
            car.insert("name".into(), format!("car{}", i + 1).into());
            car.insert("file".into(), file.clone().into());
            car.insert("offset_m".into(), (-(i as f64) * CAR_SPACING_M).into());
            toml::Value::Table(car)
        })
        .collect();
    vehicle.insert("car".into(), toml::Value::Array(train));
    let dir = case.parent().unwrap_or(Path::new("."));
    let path = dir.join(format!(
        ".railbridge-bench-scaling-{}-{cars}.toml",
        std::process::id()
    ));
    std::fs::write(&path, toml::to_string(&root)?)?;
    Ok(WrittenCase(path))
}

/// Runs `railbridge bench scaling`.
pub fn run_scaling(args: ScalingArgs) -> anyhow::Result<()> {
    let bad = |flag: &str, what: String| anyhow::Error::new(InputError::new(flag, what));
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(bad(
            "--seconds",
            format!(
                "expected a positive number of seconds, got {}",
                args.seconds
            ),
        ));
    }
    let case = args.case.clone().unwrap_or_else(|| DEFAULT_CASE.into());
    if !case.is_file() {
        return Err(bad(
            "--case",
            format!("{}: no such case file", case.display()),
        ));
    }
    if args.cars.contains(&0) {
        return Err(bad("--cars", "expected numbers of cars from 1".into()));
    }
    if args.windows.contains(&0) {
        return Err(bad("--windows", "expected window lengths from 1".into()));
    }
    let base = Variant {
        cars: 1,
        bridge: args.bridge.first().cloned().unwrap_or_else(|| "20".into()),
        window: 1,
    };
    let mut variants = vec![base.clone()];
    let mut add = |v: Variant| {
        if !variants
            .iter()
            .any(|w| w.cars == v.cars && w.bridge == v.bridge && w.window == v.window)
        {
            variants.push(v);
        }
    };
    for &cars in &args.cars {
        add(Variant {
            cars,
            ..base.clone()
        });
    }
    for bridge in &args.bridge {
        add(Variant {
            bridge: bridge.clone(),
            ..base.clone()
        });
    }
    for &window in &args.windows {
        add(Variant {
            window,
            ..base.clone()
        });
    }
    for v in &variants {
        v.bridge_value()
            .map_err(|e| InputError::new("--bridge", e))?;
    }
    let dir = super::bench::tempdir()?;
    println!(
        "{}, {} s simulated, {} placement; one factor varied at a time from the first row",
        case.display(),
        args.seconds,
        args.placement.name()
    );
    println!();
    println!(
        "| cars | bridge | window_steps | iterations / step | round trips / step | loop wall time per simulated s | × real time |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (i, v) in variants.iter().enumerate() {
        let written = if v.cars > 1 {
            Some(train_case(&case, v.cars)?)
        } else {
            None
        };
        let path = written.as_ref().map_or(case.clone(), |w| w.0.clone());
        let set = super::bench::overrides(&[
            format!("run.end_time_s={}", args.seconds),
            format!(
                "bridge.integration={}",
                v.bridge_value().map_err(|e| anyhow::anyhow!(e))?
            ),
            format!("coupling.window_steps={}", v.window),
        ])?;
        let out = dir.join(format!("variant-{i}"));
        let result = run(&RunOptions {
            placement: Some(args.placement),
            set,
            ..RunOptions::new(path, out.clone())
        });
        let bridge = if v.bridge == "direct" {
            "direct".to_string()
        } else {
            format!("{} modes", v.bridge)
        };
        match result.and_then(|_| SummaryFigures::read(&out)) {
            Ok(f) => println!(
                "| {} | {bridge} | {} | {:.2} | {:.2} | {:.2} s | {:.2} |",
                v.cars,
                v.window,
                f.iterations_mean,
                f.round_trips / f.steps.max(1.0),
                1.0 / f.real_time_factor,
                f.real_time_factor
            ),
            Err(e) => println!(
                "| {} | {bridge} | {} | failed: {} | | | |",
                v.cars,
                v.window,
                format!("{e:#}").lines().next().unwrap_or("")
            ),
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A train case keeps every other key, replaces `vehicle.file` by one
    /// `car` table per car, 26 m apart, and is removed when dropped.
    #[test]
    fn a_train_case_repeats_the_car_and_is_removed() {
        let dir = tempfile::tempdir().unwrap();
        let case = dir.path().join("c.toml");
        std::fs::write(
            &case,
            "[run]\nend_time_s = 1.0\n\n[vehicle]\nfile = \"v.toml\"\nspeed_kmh = 100.0\n",
        )
        .unwrap();
        let written = train_case(&case, 3).unwrap();
        let root: toml::Table =
            toml::from_str(&std::fs::read_to_string(&written.0).unwrap()).unwrap();
        let vehicle = root["vehicle"].as_table().unwrap();
        assert!(vehicle.get("file").is_none());
        assert_eq!(vehicle["speed_kmh"].as_float(), Some(100.0));
        let cars = vehicle["car"].as_array().unwrap();
        assert_eq!(cars.len(), 3);
        assert_eq!(cars[2]["offset_m"].as_float(), Some(-52.0));
        assert_eq!(cars[1]["file"].as_str(), Some("v.toml"));
        assert_eq!(root["run"]["end_time_s"].as_float(), Some(1.0));
        let path = written.0.clone();
        drop(written);
        assert!(!path.exists());
        let none = dir.path().join("n.toml");
        std::fs::write(&none, "[vehicle]\nspeed_kmh = 100.0\n").unwrap();
        let e = train_case(&none, 2).err().unwrap().to_string();
        assert!(e.contains("vehicle.file"), "{e}");
    }
}
