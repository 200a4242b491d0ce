//! A moving-load case (`railbridge sweep CASE.toml`): the bridge, the trains
//! × speeds sweep and the single moving load of the paper's §2.1, as a user
//! writes them, and how they become the library's inputs.
//!
//! ```toml
//! [bridge]
//! kind = "simply-supported"     # or "fe" with file = "bridges/six-span-viaduct.toml"
//! span_m = 15.0
//! mass_kg_per_m = 12000.0
//! frequency_hz = 7.0            # or flexural_rigidity_n_m2
//! damping_ratio = 0.0185        # or damping = { code = "en1991-2", material = "prestressed-concrete" }
//! modes = 3                     # default 3, at most 200
//! track = "ballasted"           # deck-acceleration limit 3.5 m/s² ("direct-fastening": 5 m/s²)
//!
//! [sweep]
//! trains = ["hslm-a"]           # library names, "hslm-a" for all ten, or paths to train CSV files
//! speed_kmh = { from = 120.0, to = 420.0, step = 5.0 }
//! point_m = 7.5                 # default: mid-deck
//! bending_moment = false        # also the bending moment at the point
//! steps_per_period = 20.0       # time steps per period of the highest mode
//!
//! [single_load]                 # the paper's Figures 1 and 2 (simply supported bridges)
//! load_kn = 200.0
//! speeds_kmh = [180.0, 360.0]
//! ```
//!
//! Files (an FE bridge file, train CSVs) are read through the caller's
//! [`FileReader`]; errors are [`SectionError`]s whose keys are full dotted
//! paths of the case (`bridge.span_m`, `sweep.trains[1]`), or name the file
//! they are in.

use super::design::{DeckTrack, SweepSummary};
use super::single::SingleLoadStudy;
use super::solver::{ModalSolver, PassageOptions};
use super::sweep::{SweepPoint, speed_range, sweep};
use super::train::Train;
use super::{BridgeMaterial, MovingLoadError, en1991_2_damping_ratio};
use crate::fe::BridgeModel;
use crate::modal_basis::{VerticalModes, simply_supported_frequency, simply_supported_rigidity};
use railbridge_schemas::files::{FileReader, FileText, SectionError};
use railbridge_schemas::params::ParamError;
use serde::{Deserialize, Serialize};

/// A moving-load case file (module docs).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingLoadCase {
    /// `[bridge]`.
    pub bridge: BridgeSpec,
    /// `[sweep]`: trains × speeds.
    pub sweep: Option<SweepSpec>,
    /// `[single_load]`: the single moving load of the paper's §2.1.
    pub single_load: Option<SingleLoadSpec>,
}

/// The kind of bridge of a moving-load case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BridgeKind {
    /// A simply supported span with its analytic sine modes.
    SimplySupported,
    /// An FE bridge file and its vertical bending modes.
    Fe,
}

/// `[bridge]` of a moving-load case.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeSpec {
    /// Simply supported span or FE bridge file.
    pub kind: BridgeKind,
    /// Span (m), simply supported.
    pub span_m: Option<f64>,
    /// Mass per length (kg/m), simply supported.
    pub mass_kg_per_m: Option<f64>,
    /// Fundamental frequency (Hz), simply supported (or `flexural_rigidity_n_m2`).
    pub frequency_hz: Option<f64>,
    /// EI (N m²), simply supported (or `frequency_hz`).
    pub flexural_rigidity_n_m2: Option<f64>,
    /// Modal damping ratio (fraction), or `damping`.
    pub damping_ratio: Option<f64>,
    /// Damping from a design code (or `damping_ratio`).
    pub damping: Option<DampingCode>,
    /// Number of modes (default 3, at most 200).
    pub modes: Option<usize>,
    /// FE bridge file (kind = "fe"), relative to the case file.
    pub file: Option<String>,
    /// The track on the deck (the acceleration limit); default ballasted.
    #[serde(default)]
    pub track: DeckTrack,
}

/// A design code for damping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum DampingCodeName {
    /// EN 1991-2 Table 6.6 ([`en1991_2_damping_ratio`]).
    #[serde(rename = "en1991-2")]
    En1991_2,
}

/// Damping from a design code: `{ code = "en1991-2", material = "prestressed-concrete" }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingCode {
    /// The code.
    pub code: DampingCodeName,
    /// The bridge type of the code's table.
    pub material: BridgeMaterial,
    /// Span used in the table (m); default the span (or the longest FE span).
    pub span_m: Option<f64>,
}

/// `[sweep]` of a moving-load case.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Library names, "hslm-a" for all ten, or paths to CSV files (a name
    /// ending in `.csv` or with a `/` is a path, relative to the case file).
    pub trains: Vec<String>,
    /// Speed range (km/h).
    pub speed_kmh: SpeedRange,
    /// Response point (m); default mid-deck (midspan of a simply supported bridge).
    pub point_m: Option<f64>,
    /// Also compute the bending moment at the point.
    pub bending_moment: Option<bool>,
    /// Time steps per period of the highest mode (default 20, at least 4).
    pub steps_per_period: Option<f64>,
}

/// `{ from, to, step }` in km/h.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedRange {
    /// First speed.
    pub from: f64,
    /// Last speed (inclusive).
    pub to: f64,
    /// Step.
    pub step: f64,
}

/// `[single_load]` of a moving-load case.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SingleLoadSpec {
    /// The load (kN).
    pub load_kn: f64,
    /// Speeds of the time histories (km/h).
    pub speeds_kmh: Vec<f64>,
}

/// What a sweep summary says of its bridge (the `bridge` entry of `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum BridgeDescription {
    /// A simply supported span.
    SimplySupported {
        /// Span (m).
        span_m: f64,
        /// Mass per length (kg/m).
        mass_kg_per_m: f64,
        /// EI (N m²).
        flexural_rigidity_n_m2: f64,
        /// f₁ (Hz).
        fundamental_frequency_hz: f64,
        /// ζ of every mode.
        damping_ratio: f64,
        /// Frequencies of the modes (Hz).
        modes: Vec<f64>,
        /// The track on the deck.
        track: DeckTrack,
    },
    /// An FE bridge file.
    Fe {
        /// The bridge file's path.
        file: String,
        /// Deck length (m).
        deck_length_m: f64,
        /// Frequencies of the vertical modes (Hz).
        modes: Vec<f64>,
        /// Their damping ratios.
        damping_ratios: Vec<f64>,
        /// The track on the deck.
        track: DeckTrack,
    },
}

/// The bridge of a moving-load case, ready for the solvers.
#[derive(Debug, Clone)]
pub struct DesignBridge {
    /// The vertical modes.
    pub basis: VerticalModes,
    /// What the summary says of it.
    pub description: BridgeDescription,
    /// The track on the deck.
    pub track: DeckTrack,
    /// The span of a simply supported bridge (m), for the single-load figures.
    pub simple_span_m: Option<f64>,
}

/// The sweep of a case, resolved: trains, speeds and passage options.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    /// The trains, in case order.
    pub trains: Vec<Train>,
    /// The speeds (km/h).
    pub speeds_kmh: Vec<f64>,
    /// The step of the speed range as given (km/h).
    pub speed_step_kmh: f64,
    /// The options of every passage (the speed is set per passage).
    pub options: PassageOptions,
}

impl SweepPlan {
    /// Runs every train at every speed over the deck of `solver` (see
    /// [`sweep`]); `progress` is called once per passage, from any thread.
    pub fn run(
        &self,
        solver: &ModalSolver,
        progress: &(dyn Fn() + Sync),
    ) -> Result<Vec<SweepPoint>, MovingLoadError> {
        sweep(
            solver,
            &self.trains,
            &self.speeds_kmh,
            &self.options,
            progress,
        )
    }

    /// The summary of the sweep's `points` on a deck with `track`, computed
    /// in `compute_time_s`.
    pub fn summary(
        &self,
        points: &[SweepPoint],
        track: DeckTrack,
        compute_time_s: f64,
    ) -> Result<SweepSummary, MovingLoadError> {
        let names: Vec<String> = self.trains.iter().map(|t| t.name.clone()).collect();
        SweepSummary::new(
            &names,
            &self.speeds_kmh,
            self.speed_step_kmh,
            self.options.point_m,
            points,
            track,
            compute_time_s,
        )
    }
}

fn key(key: &str, message: impl std::fmt::Display) -> SectionError {
    SectionError::key(key, message.to_string())
}

fn require(k: &str, v: Option<f64>, what: &str) -> Result<f64, SectionError> {
    match v {
        None => Err(key(k, format!("missing: expected {what}"))),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(key(k, format!("expected {what}, got {x}"))),
    }
}

impl MovingLoadCase {
    /// Checks that the case asks for something: a `[sweep]` or a `[single_load]`.
    pub fn check(&self) -> Result<(), SectionError> {
        if self.sweep.is_none() && self.single_load.is_none() {
            return Err(SectionError::from(ParamError::message(
                "expected a [sweep] table (trains and speed_kmh) or a [single_load] table",
            )));
        }
        Ok(())
    }

    /// Checks the whole case without solving anything (no eigen solve, no
    /// passage): what `railbridge validate` runs. Files are read through `files`.
    pub fn validate(&self, files: &dyn FileReader) -> Result<(), SectionError> {
        self.check()?;
        let length_m = self.bridge.check(files).map_err(|e| e.within("bridge"))?;
        if let Some(s) = &self.sweep {
            s.plan(files, length_m).map_err(|e| e.within("sweep"))?;
        }
        self.single_load_span(self.bridge.simple_span())?;
        Ok(())
    }

    /// The bridge of `[bridge]`, its file (kind = "fe") read through `files`.
    pub fn bridge(&self, files: &dyn FileReader) -> Result<DesignBridge, SectionError> {
        self.bridge.build(files).map_err(|e| e.within("bridge"))
    }

    /// The sweep of `[sweep]` over `bridge` (`None` without one), its train
    /// files read through `files`.
    pub fn sweep(
        &self,
        files: &dyn FileReader,
        bridge: &DesignBridge,
    ) -> Result<Option<SweepPlan>, SectionError> {
        self.sweep
            .as_ref()
            .map(|s| {
                s.plan(files, bridge.basis.length_m)
                    .map_err(|e| e.within("sweep"))
            })
            .transpose()
    }

    /// The single-load figures of `[single_load]` over `bridge` (`None` without one).
    pub fn single_load(
        &self,
        bridge: &DesignBridge,
    ) -> Result<Option<SingleLoadStudy>, SectionError> {
        let (Some(sl), Some(span_m)) = (
            &self.single_load,
            self.single_load_span(bridge.simple_span_m)?,
        ) else {
            return Ok(None);
        };
        SingleLoadStudy::new(&bridge.basis, span_m, sl.load_kn, &sl.speeds_kmh)
            .map(Some)
            .map_err(|e| key("bridge", e))
    }

    /// Checks `[single_load]` (if any) over a bridge whose simply supported
    /// span is `simple_span_m`, and gives the span.
    fn single_load_span(&self, simple_span_m: Option<f64>) -> Result<Option<f64>, SectionError> {
        let Some(sl) = &self.single_load else {
            return Ok(None);
        };
        let Some(span_m) = simple_span_m else {
            return Err(key(
                "single_load",
                "the single-load figures need a simply supported bridge (kind = \"simply-supported\")",
            ));
        };
        if !(sl.load_kn.is_finite() && sl.load_kn > 0.0) {
            return Err(key(
                "single_load.load_kn",
                format!("expected a positive load in kN, got {}", sl.load_kn),
            ));
        }
        if sl.speeds_kmh.is_empty() || sl.speeds_kmh.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(key(
                "single_load.speeds_kmh",
                "expected a non-empty list of positive speeds in km/h",
            ));
        }
        Ok(Some(span_m))
    }
}

impl BridgeSpec {
    /// The damping ratio of `damping_ratio` or `damping` (for a bridge of
    /// span `span_m`), if given.
    fn damping_ratio(&self, span_m: f64) -> Result<Option<f64>, SectionError> {
        match (self.damping_ratio, &self.damping) {
            (Some(_), Some(_)) => Err(key(
                "damping",
                "give either damping_ratio or damping, not both",
            )),
            (Some(z), None) if z.is_finite() && (0.0..1.0).contains(&z) => Ok(Some(z)),
            (Some(z), None) => Err(key(
                "damping_ratio",
                format!("expected a ratio in [0, 1) (e.g. 0.0185 for 1.85 %), got {z}"),
            )),
            (None, Some(d)) => {
                let DampingCodeName::En1991_2 = d.code;
                en1991_2_damping_ratio(d.material, d.span_m.unwrap_or(span_m))
                    .map(Some)
                    .map_err(|e| key("damping.span_m", e))
            }
            (None, None) => Ok(None),
        }
    }

    /// The span of a simply supported bridge, as given.
    fn simple_span(&self) -> Option<f64> {
        (self.kind == BridgeKind::SimplySupported).then_some(self.span_m.unwrap_or(f64::NAN))
    }

    /// The number of modes (default 3, 1 to 200).
    fn mode_count(&self) -> Result<usize, SectionError> {
        let n_modes = self.modes.unwrap_or(3);
        if n_modes == 0 || n_modes > 200 {
            return Err(key(
                "modes",
                format!("expected a number of modes in 1..=200, got {n_modes}"),
            ));
        }
        Ok(n_modes)
    }

    /// Checks the bridge without an eigen solve (keys relative to
    /// `[bridge]`) and gives its deck length (m).
    pub fn check(&self, files: &dyn FileReader) -> Result<f64, SectionError> {
        let n_modes = self.mode_count()?;
        match self.kind {
            BridgeKind::SimplySupported => Ok(self.simply_supported(n_modes)?.basis.length_m),
            BridgeKind::Fe => {
                let (model, _) = self.fe_model(files, n_modes)?;
                self.damping_ratio(model.longest_span_m())?;
                Ok(model.deck_length_m())
            }
        }
    }

    /// The bridge (keys relative to `[bridge]`), its file read through `files`.
    pub fn build(&self, files: &dyn FileReader) -> Result<DesignBridge, SectionError> {
        let n_modes = self.mode_count()?;
        match self.kind {
            BridgeKind::SimplySupported => self.simply_supported(n_modes),
            BridgeKind::Fe => self.fe(files, n_modes),
        }
    }

    fn simply_supported(&self, n_modes: usize) -> Result<DesignBridge, SectionError> {
        if self.file.is_some() {
            return Err(key(
                "file",
                "only for kind = \"fe\"; a simply supported bridge is given by span_m, mass_kg_per_m and frequency_hz",
            ));
        }
        let span = require("span_m", self.span_m, "a positive span in m")?;
        let m = require(
            "mass_kg_per_m",
            self.mass_kg_per_m,
            "a positive mass per length in kg/m",
        )?;
        let ei = match (self.frequency_hz, self.flexural_rigidity_n_m2) {
            (Some(_), Some(_)) => {
                return Err(key(
                    "frequency_hz",
                    "give either frequency_hz or flexural_rigidity_n_m2, not both",
                ));
            }
            (Some(f), None) => simply_supported_rigidity(
                span,
                m,
                require("frequency_hz", Some(f), "a positive frequency in Hz")?,
            ),
            (None, Some(ei)) => {
                require("flexural_rigidity_n_m2", Some(ei), "a positive EI in N m²")?
            }
            (None, None) => {
                return Err(key(
                    "frequency_hz",
                    "missing: expected frequency_hz (Hz) or flexural_rigidity_n_m2 (N m²)",
                ));
            }
        };
        let zeta = self.damping_ratio(span)?.ok_or_else(|| {
            key(
                "damping_ratio",
                "missing: expected damping_ratio (e.g. 0.0185) or damping = { code = \"en1991-2\", material = \"prestressed-concrete\" }",
            )
        })?;
        let basis = VerticalModes::simply_supported(span, m, ei, n_modes, zeta);
        Ok(DesignBridge {
            description: BridgeDescription::SimplySupported {
                span_m: span,
                mass_kg_per_m: m,
                flexural_rigidity_n_m2: ei,
                fundamental_frequency_hz: simply_supported_frequency(span, m, ei),
                damping_ratio: zeta,
                modes: basis.modes.iter().map(|m| m.frequency_hz).collect(),
                track: self.track,
            },
            basis,
            track: self.track,
            simple_span_m: Some(span),
        })
    }

    /// The FE model of `file` (checked: the keys of a simply supported
    /// bridge are refused, at most as many modes as free DOFs) and the file.
    fn fe_model(
        &self,
        files: &dyn FileReader,
        n_modes: usize,
    ) -> Result<(BridgeModel, FileText), SectionError> {
        for (k, v) in [
            ("span_m", self.span_m),
            ("mass_kg_per_m", self.mass_kg_per_m),
            ("frequency_hz", self.frequency_hz),
            ("flexural_rigidity_n_m2", self.flexural_rigidity_n_m2),
        ] {
            if v.is_some() {
                return Err(key(
                    k,
                    "not used with kind = \"fe\": the bridge file gives the deck",
                ));
            }
        }
        let written = self.file.as_deref().ok_or_else(|| {
            key(
                "file",
                "missing: expected the path of the FE bridge file (relative to the case file)",
            )
        })?;
        let file = files.read("file", written)?;
        let model = BridgeModel::from_toml_str(&file.text)
            .map_err(|e| SectionError::in_file(&file.path, e.to_param_error()))?;
        model
            .check_mode_count("modes", n_modes)
            .map_err(|e| SectionError::from(e.to_param_error()))?;
        Ok((model, file))
    }

    fn fe(&self, files: &dyn FileReader, n_modes: usize) -> Result<DesignBridge, SectionError> {
        let (model, file) = self.fe_model(files, n_modes)?;
        let mut basis = model
            .vertical_modes(n_modes)
            .map_err(|e| SectionError::in_file(&file.path, e.to_param_error()))?;
        if basis.modes.len() < n_modes {
            return Err(key(
                "modes",
                format!(
                    "the bridge has only {} vertical modes, {n_modes} asked",
                    basis.modes.len()
                ),
            ));
        }
        if let Some(z) = self.damping_ratio(model.longest_span_m())? {
            for m in &mut basis.modes {
                m.damping_ratio = z;
            }
        }
        Ok(DesignBridge {
            description: BridgeDescription::Fe {
                file: file.path.clone(),
                deck_length_m: basis.length_m,
                modes: basis.modes.iter().map(|m| m.frequency_hz).collect(),
                damping_ratios: basis.modes.iter().map(|m| m.damping_ratio).collect(),
                track: self.track,
            },
            basis,
            track: self.track,
            simple_span_m: None,
        })
    }
}

impl SweepSpec {
    /// The trains, speeds and passage options over a deck of `deck_length_m`
    /// (keys relative to `[sweep]`), train files read through `files`.
    pub fn plan(
        &self,
        files: &dyn FileReader,
        deck_length_m: f64,
    ) -> Result<SweepPlan, SectionError> {
        let trains = self.trains(files)?;
        let r = self.speed_kmh;
        let speeds_kmh = speed_range(r.from, r.to, r.step).map_err(|e| match e {
            // The key once, then what was expected.
            MovingLoadError::OutOfRange {
                what,
                expected,
                got,
            } => key(
                &what,
                format!(
                    "expected {expected}, got {}",
                    railbridge_schemas::params::number(got)
                ),
            ),
            e => key("speed_kmh", e),
        })?;
        let point = self.point_m.unwrap_or(0.5 * deck_length_m);
        let length_m = deck_length_m;
        if !(point.is_finite() && (0.0..=length_m).contains(&point)) {
            return Err(key(
                "point_m",
                format!("expected a point on the deck in [0, {length_m}] m, got {point}"),
            ));
        }
        let mut options = PassageOptions::new(1.0, point);
        options.bending_moment = self.bending_moment.unwrap_or(false);
        if let Some(s) = self.steps_per_period {
            if !(s.is_finite() && s >= 4.0) {
                return Err(key(
                    "steps_per_period",
                    format!("expected at least 4, got {s}"),
                ));
            }
            options.steps_per_period = s;
        }
        Ok(SweepPlan {
            trains,
            speeds_kmh,
            speed_step_kmh: r.step,
            options,
        })
    }

    /// The trains: library names, `hslm-a` for HSLM-A1…A10, or CSV files
    /// (`position_m,load_n`) read through `files`, named by their file stem.
    pub fn trains(&self, files: &dyn FileReader) -> Result<Vec<Train>, SectionError> {
        if self.trains.is_empty() {
            return Err(key(
                "trains",
                "expected at least one train (e.g. [\"hslm-a\"]); `railbridge trains` lists them",
            ));
        }
        let mut out: Vec<Train> = Vec::new();
        for (i, n) in self.trains.iter().enumerate() {
            let k = format!("trains[{i}]");
            if n.eq_ignore_ascii_case("hslm-a") {
                for j in 1..=10 {
                    out.push(Train::hslm_a(j).map_err(|e| key(&k, e))?);
                }
            } else if n.ends_with(".csv") || n.contains('/') || n.contains('\\') {
                let file = files.read(&k, n)?;
                let train = Train::from_csv_str(file.stem(), &file.text).map_err(|e| {
                    SectionError::in_file(&file.path, ParamError::message(e.to_string()))
                })?;
                out.push(train);
            } else {
                out.push(Train::from_library(n).map_err(|e| key(&k, e))?);
            }
        }
        let mut seen = std::collections::HashSet::new();
        if let Some(t) = out.iter().find(|t| !seen.insert(t.name.clone())) {
            return Err(key("trains", format!("train `{}` is listed twice", t.name)));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railbridge_schemas::files::InMemoryFiles;

    const GOOD: &str = r#"
[bridge]
kind = "simply-supported"
span_m = 15.0
mass_kg_per_m = 12000.0
frequency_hz = 7.0
damping_ratio = 0.0185
modes = 3

[sweep]
trains = ["hslm-a1", "hslm-a2"]
speed_kmh = { from = 200.0, to = 220.0, step = 10.0 }
"#;

    fn case(text: &str) -> Result<MovingLoadCase, SectionError> {
        Ok(railbridge_schemas::params::from_toml_str(text)?)
    }

    /// The sweep of `text`, after the cheap validation (which must agree).
    fn resolve(text: &str, files: &InMemoryFiles) -> Result<SweepPlan, SectionError> {
        let c = case(text)?;
        let checked = c.validate(files);
        let resolved = c.bridge(files).and_then(|b| c.sweep(files, &b));
        assert_eq!(
            checked.as_ref().err(),
            resolved.as_ref().err(),
            "validate = resolve"
        );
        Ok(resolved?.expect("a sweep"))
    }

    /// The key of the error of `text`.
    fn error(text: &str) -> String {
        let e = resolve(text, &InMemoryFiles::default()).unwrap_err();
        e.to_string()
    }

    #[test]
    fn a_good_case_resolves() {
        let c = case(GOOD).unwrap();
        let b = c.bridge(&InMemoryFiles::default()).unwrap();
        assert_eq!(b.track, DeckTrack::Ballasted);
        assert_eq!(b.basis.modes.len(), 3);
        // Reference: f₁ of the file, fₙ = n² f₁ for a simply supported span.
        assert!((b.basis.modes[1].frequency_hz - 28.0).abs() < 1e-9);
        let p = resolve(GOOD, &InMemoryFiles::default()).unwrap();
        assert_eq!(p.speeds_kmh, [200.0, 210.0, 220.0]);
        assert_eq!(p.trains.len(), 2);
        assert_eq!(p.options.point_m, 7.5);
        assert!(!p.options.bending_moment);
        let v = serde_json::to_value(&b.description).unwrap();
        assert_eq!(v["kind"], "simply-supported");
        assert_eq!(v["track"], "ballasted");
        let f1 = v["fundamental_frequency_hz"].as_f64().unwrap();
        assert!((f1 - 7.0).abs() < 1e-12, "{f1}");
    }

    #[test]
    fn bad_cases_name_the_key() {
        for (text, k) in [
            (
                GOOD.replace(r#"["hslm-a1", "hslm-a2"]"#, "[]"),
                "sweep.trains",
            ),
            (
                GOOD.replace("from = 200.0, to = 220.0", "from = 220.0, to = 200.0"),
                "sweep.speed_kmh.to",
            ),
            (
                GOOD.replace("span_m = 15.0", "span_m = -15.0"),
                "bridge.span_m",
            ),
            (GOOD.replace("hslm-a2", "hslm-b7"), "sweep.trains[1]"),
            (GOOD.replace("modes = 3", "modes = 0"), "bridge.modes"),
            (GOOD.replace("hslm-a2", "hslm-a1"), "sweep.trains"),
            (
                GOOD.replace(
                    "modes = 3",
                    "modes = 3\ndamping = { code = \"en1991-2\", material = \"steel\" }",
                ),
                "bridge.damping",
            ),
            (format!("{GOOD}point_m = 16.0\n"), "sweep.point_m"),
            (
                format!("{GOOD}steps_per_period = 3.0\n"),
                "sweep.steps_per_period",
            ),
            (
                GOOD.replace("kind = \"simply-supported\"", "kind = \"fe\""),
                "bridge.span_m",
            ),
        ] {
            let e = error(&text);
            assert!(e.starts_with(&format!("key `{k}`: ")), "{k}: {e}");
        }
        for (text, k) in [
            (
                GOOD.replace("modes = 3", "modes = 3\nspan_ft = 3.0"),
                "span_ft",
            ),
            (
                GOOD.replace("modes = 3", "modes = 3\ntrack = \"gravel\""),
                "bridge.track",
            ),
            (
                GOOD.replace("simply-supported", "cantilever"),
                "bridge.kind",
            ),
        ] {
            let e = case(&text).unwrap_err().to_string();
            assert!(e.contains(k), "{k}: {e}");
        }
        let e = case("[bridge]\nkind = \"fe\"\n")
            .unwrap()
            .check()
            .unwrap_err();
        assert!(e.to_string().contains("[sweep]"), "{e}");
    }

    // Reference: EN 1991-2 Table 6.6, reinforced concrete (filler beam) of
    // span 15 m: 1.5 + 0.07 (20 − 15) = 1.85 %. Tolerance 1e-12.
    #[test]
    fn damping_from_the_code_and_the_material_names() {
        for material in ["reinforced-concrete", "filler-beam"] {
            let text = GOOD.replace(
                "damping_ratio = 0.0185",
                &format!("damping = {{ code = \"en1991-2\", material = \"{material}\" }}"),
            );
            let b = case(&text)
                .unwrap()
                .bridge(&InMemoryFiles::default())
                .unwrap();
            assert!((b.basis.modes[0].damping_ratio - 0.0185).abs() < 1e-12);
        }
        let e = case(&GOOD.replace(
            "damping_ratio = 0.0185",
            "damping = { code = \"en1992\", material = \"steel\" }",
        ))
        .unwrap_err();
        assert!(e.to_string().contains("bridge.damping.code"), "{e}");
    }

    #[test]
    fn train_files_are_read_through_the_reader() {
        let files = InMemoryFiles::default()
            .with("t.csv", "position_m,load_n\n0,1e5\n5,1e5\n")
            .with("bad.csv", "position_m,load_n\n0,1e5\n5,heavy\n");
        let p = resolve(&GOOD.replace("\"hslm-a2\"", "\"t.csv\""), &files).unwrap();
        assert_eq!(p.trains[1].name, "t");
        assert_eq!(p.trains[1].axles.len(), 2);
        let e = resolve(&GOOD.replace("\"hslm-a2\"", "\"bad.csv\""), &files).unwrap_err();
        assert_eq!(e.file.as_deref(), Some("bad.csv"));
        assert!(e.to_string().contains("line 3"), "{e}");
        let e = resolve(&GOOD.replace("\"hslm-a2\"", "\"none.csv\""), &files).unwrap_err();
        assert!(e.to_string().starts_with("key `sweep.trains[1]`: "), "{e}");
    }

    const TWO_SPANS: &str = r#"
[deck]
spans_m = [10.0, 14.0]
section = "s"
[sections.s]
youngs_modulus_pa = 3.5e10
shear_modulus_pa = 1.5e10
area_m2 = 5.0
iy_m4 = 3.0
iz_m4 = 12.0
torsion_constant_m4 = 4.0
mass_kg_per_m = 15000.0
polar_mass_moment_kg_m2_per_m = 1.2e5
[[supports]]
at_m = [0.0, 10.0, 24.0]
fixed = ["uy", "uz", "rx"]
[[supports]]
at_m = [0.0]
fixed = ["ux"]
"#;

    // An FE bridge file read through the reader: its vertical modes, the
    // default point mid-deck, EN 1991-2 damping on the longest span
    // (prestressed concrete, L = 14 m: 1.0 + 0.07 (20 − 14) = 1.42 %,
    // tolerance 1e-12); errors in the file name the file.
    #[test]
    fn an_fe_bridge_is_read_through_the_reader() {
        let files = InMemoryFiles::default().with("b/two.toml", TWO_SPANS);
        let text = "[bridge]\nkind = \"fe\"\nfile = \"b/two.toml\"\nmodes = 2\ndamping = { code = \"en1991-2\", material = \"prestressed-concrete\" }\n[sweep]\ntrains = [\"hslm-a1\"]\nspeed_kmh = { from = 200.0, to = 210.0, step = 10.0 }\n";
        let p = resolve(text, &files).unwrap();
        assert_eq!(p.options.point_m, 12.0);
        let b = case(text).unwrap().bridge(&files).unwrap();
        assert_eq!(b.basis.modes.len(), 2);
        assert!((b.basis.modes[1].damping_ratio - 0.0142).abs() < 1e-12);
        assert!(b.simple_span_m.is_none());
        let v = serde_json::to_value(&b.description).unwrap();
        assert_eq!(
            (v["kind"].as_str(), v["file"].as_str()),
            (Some("fe"), Some("b/two.toml"))
        );
        let bad = InMemoryFiles::default().with(
            "b/two.toml",
            &TWO_SPANS.replace("[10.0, 14.0]", "[10.0, -14.0]"),
        );
        let e = resolve(text, &bad).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("b/two.toml: key `deck.spans_m[1]`"),
            "{e}"
        );
        let e = resolve(&text.replace("modes = 2", "modes = 200"), &files).unwrap_err();
        assert!(e.to_string().starts_with("key `bridge.modes`: "), "{e}");
    }

    // The single-load figures need a simply supported bridge and valid loads.
    #[test]
    fn single_load_checks() {
        let base = "[bridge]\nkind = \"simply-supported\"\nspan_m = 15.0\nmass_kg_per_m = 12000.0\nfrequency_hz = 7.0\ndamping_ratio = 0.0185\nmodes = 1\n";
        let ok = format!("{base}[single_load]\nload_kn = 200.0\nspeeds_kmh = [180.0, 360.0]\n");
        let c = case(&ok).unwrap();
        let b = c.bridge(&InMemoryFiles::default()).unwrap();
        assert!(c.single_load(&b).unwrap().is_some());
        for (text, k) in [
            (
                ok.replace("load_kn = 200.0", "load_kn = -1.0"),
                "single_load.load_kn",
            ),
            (ok.replace("[180.0, 360.0]", "[]"), "single_load.speeds_kmh"),
        ] {
            let c = case(&text).unwrap();
            let b = c.bridge(&InMemoryFiles::default()).unwrap();
            let e = c.single_load(&b).unwrap_err().to_string();
            assert!(e.starts_with(&format!("key `{k}`")), "{e}");
        }
    }
}
