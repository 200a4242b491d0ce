//! The bridge file (TOML) and the finite-element model built from it.
//!
//! # Frames
//! The model is built in the **deck frame**: x along the deck reference axis
//! (s = x, from 0 at the first abutment), y lateral, z vertical (up). Nodal DOFs
//! are `[ux, uy, uz, rx, ry, rz]` in that frame at every node, so support
//! constraints name deck-frame components. The deck frame is placed in the
//! inertial frame by `deck.origin_m` and `deck.direction` (default: the inertial
//! frame itself); kinematics and loads at the API are in inertial components.
//!
//! # The file
//! ```toml
//! name = "two spans"
//! [deck]
//! spans_m = [30.0, 30.0]          # any number of spans, any lengths
//! element_length_m = 1.0          # default 1 m (as in the paper); each span is cut into equal elements
//!                                 # (at most MAX_ELEMENTS = 100 000 elements in the model)
//! section = "deck"                # one section for all spans, or span_sections = ["a", "b"]
//! [sections.deck]
//! youngs_modulus_pa = 3.6e10
//! shear_modulus_pa = 1.5e10
//! area_m2 = 8.0
//! iy_m4 = 6.0                      # about the lateral axis y: vertical bending
//! iz_m4 = 20.0                     # about the vertical axis z: lateral bending
//! torsion_constant_m4 = 10.0
//! mass_kg_per_m = 2.0e4
//! polar_mass_moment_kg_m2_per_m = 2.5e5
//! [[supports]]                     # constraints per DOF (deck frame) at deck stations
//! name = "abutments"
//! at_m = [0.0, 60.0]
//! fixed = ["uy", "uz", "rx"]
//! [[supports]]
//! name = "fixed bearing"
//! at_m = [0.0]
//! fixed = ["ux"]
//! [[supports]]
//! name = "pier"
//! at_m = [30.0]
//! fixed = ["uy", "uz"]
//! ```
//! Optional tables: `[[piers]]` (columns: `at_m`, `height_m`, `section`,
//! `element_length_m`, `connection` = deck DOFs tied to the column top, default
//! all six; the column base is clamped), `[track]` (`lateral_offset_m`,
//! `vertical_offset_m` of the track centre from the deck axis — ρ̃_t of eq. (7) —
//! and `gauge_m`), `[damping]` (`kind = "modal"` with `ratio` or `ratios`, and
//! optionally `damped_modes` = the number of lowest modes that carry them in
//! direct integration, default the number of `ratios` or 20 with one `ratio`;
//! or `kind = "rayleigh"` with `frequencies_hz = [f1, f2]`, `ratios = [ζ1, ζ2]`;
//! without it the bridge is undamped).

use super::FeError;
use super::element::{BeamElement, SectionProperties, element_frame};
use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The six nodal DOFs, named in the deck frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    /// Longitudinal displacement (along the deck).
    Ux,
    /// Lateral displacement.
    Uy,
    /// Vertical displacement.
    Uz,
    /// Rotation about the deck axis (torsion).
    Rx,
    /// Rotation about the lateral axis (vertical bending slope).
    Ry,
    /// Rotation about the vertical axis (lateral bending slope).
    Rz,
}

impl Dof {
    /// All six, in nodal order.
    pub const ALL: [Dof; 6] = [Dof::Ux, Dof::Uy, Dof::Uz, Dof::Rx, Dof::Ry, Dof::Rz];
    /// Index 0..6 within a node.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// `[deck]` table of the bridge file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeckSpec {
    /// Span lengths in order (m), first from s = 0.
    pub spans_m: Vec<f64>,
    /// Target element length (m); each span gets ⌈L/h⌉ equal elements. Default 1 m.
    #[serde(default)]
    pub element_length_m: Option<f64>,
    /// Name of the section (in `[sections]`) for all spans.
    #[serde(default)]
    pub section: Option<String>,
    /// One section name per span (instead of `section`).
    #[serde(default)]
    pub span_sections: Option<Vec<String>>,
    /// Inertial position of s = 0 (m). Default [0, 0, 0].
    #[serde(default)]
    pub origin_m: Option<[f64; 3]>,
    /// Inertial direction of the deck axis (any length, not vertical). Default [1, 0, 0].
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
}

/// `[[supports]]`: DOFs fixed at deck stations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    /// Name used in messages (optional).
    #[serde(default)]
    pub name: Option<String>,
    /// Deck stations s (m); each must be a deck node.
    pub at_m: Vec<f64>,
    /// Fixed DOFs, deck frame: any of "ux", "uy", "uz", "rx", "ry", "rz".
    pub fixed: Vec<Dof>,
}

/// `[[piers]]`: piers modelled as columns below deck stations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PierSpec {
    /// Name used in messages (optional).
    #[serde(default)]
    pub name: Option<String>,
    /// Deck stations s (m) of the piers (deck nodes).
    pub at_m: Vec<f64>,
    /// Height from the clamped base to the deck axis (m).
    pub height_m: f64,
    /// Section name. Column local axes: y = deck lateral, z = −deck longitudinal;
    /// so `iz_m4` governs lateral sway and `iy_m4` longitudinal sway.
    pub section: String,
    /// Target element length (m); default the deck's.
    #[serde(default)]
    pub element_length_m: Option<f64>,
    /// Deck DOFs tied to the column top (default all six: monolithic).
    #[serde(default)]
    pub connection: Option<Vec<Dof>>,
}

/// `[track]`: where the track runs on the deck section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSpec {
    /// Lateral offset of the track centre from the deck axis (m), section frame.
    #[serde(default)]
    pub lateral_offset_m: f64,
    /// Vertical offset of the track centre (top of rail mid-point) above the deck axis (m).
    #[serde(default)]
    pub vertical_offset_m: f64,
    /// Rail gauge (m); the rail points are at ±gauge/2 from the track centre. Default 1.435.
    #[serde(default = "default_gauge")]
    pub gauge_m: f64,
}

fn default_gauge() -> f64 {
    1.435
}

impl Default for TrackSpec {
    fn default() -> Self {
        Self {
            lateral_offset_m: 0.0,
            vertical_offset_m: 0.0,
            gauge_m: default_gauge(),
        }
    }
}

/// `[damping]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DampingSpec {
    /// Modal damping: one ratio for all modes, or one per mode (in frequency order).
    Modal {
        /// ζ for every mode.
        #[serde(default)]
        ratio: Option<f64>,
        /// ζ per mode, lowest first.
        #[serde(default)]
        ratios: Option<Vec<f64>>,
        /// Direct integration: the number N of lowest modes that carry the ratios
        /// (C = Σᵢ≤N 2ζᵢωᵢ (Mφᵢ)(Mφᵢ)ᵀ; the modes above N are undamped). Default:
        /// the number of `ratios`, or 20 with one `ratio`. Modal superposition
        /// damps every mode it keeps and ignores this key.
        #[serde(default)]
        damped_modes: Option<usize>,
    },
    /// Rayleigh C = a₀ M + a₁ K with ζ(f₁) = ζ₁ and ζ(f₂) = ζ₂.
    Rayleigh {
        /// The two frequencies (Hz).
        frequencies_hz: [f64; 2],
        /// The damping ratios at those frequencies.
        ratios: [f64; 2],
    },
}

/// The whole bridge file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeFile {
    /// Name of the bridge.
    #[serde(default)]
    pub name: Option<String>,
    /// The deck.
    pub deck: DeckSpec,
    /// Named sections: `[sections.NAME]`, a cross-section and its material
    /// (all keys required, SI).
    pub sections: BTreeMap<String, SectionProperties>,
    /// Supports at deck stations.
    #[serde(default)]
    pub supports: Vec<SupportSpec>,
    /// Piers as columns.
    #[serde(default)]
    pub piers: Vec<PierSpec>,
    /// Track data.
    #[serde(default)]
    pub track: Option<TrackSpec>,
    /// Damping.
    #[serde(default)]
    pub damping: Option<DampingSpec>,
}

/// Damping of the model, resolved from `[damping]`.
#[derive(Debug, Clone, PartialEq)]
pub enum Damping {
    /// No structural damping.
    None,
    /// Modal ratios: one value for all modes, or one per mode.
    Modal {
        /// One ratio (all modes) or one per mode, lowest first.
        ratios: Vec<f64>,
        /// Direct integration: the number of lowest modes that carry them
        /// (`None`: the number of ratios, or [`DEFAULT_DAMPED_MODES`] with one ratio).
        damped_modes: Option<usize>,
    },
    /// Rayleigh C = a₀ M + a₁ K.
    Rayleigh {
        /// a₀ (1/s).
        mass_coefficient: f64,
        /// a₁ (s).
        stiffness_coefficient: f64,
    },
}

/// Damped modes of direct integration with one modal `ratio` and no `damped_modes`.
pub const DEFAULT_DAMPED_MODES: usize = 20;

impl Damping {
    /// Direct integration with modal damping: the number of lowest modes that
    /// carry the ratios (0 without modal damping).
    pub fn damped_modes(&self) -> usize {
        match self {
            Damping::Modal {
                damped_modes: Some(n),
                ..
            } => *n,
            Damping::Modal { ratios, .. } if ratios.len() == 1 => DEFAULT_DAMPED_MODES,
            Damping::Modal { ratios, .. } => ratios.len(),
            _ => 0,
        }
    }

    /// Damping ratio of mode `index` (0-based, frequency order) of circular
    /// frequency ω: Rayleigh gives ζ = a₀/(2ω) + a₁ω/2.
    pub fn ratio(&self, index: usize, omega: f64) -> Result<f64, FeError> {
        match self {
            Damping::None => Ok(0.0),
            Damping::Modal { ratios: r, .. } if r.len() == 1 => Ok(r[0]),
            Damping::Modal { ratios: r, .. } => r.get(index).copied().ok_or_else(|| {
                FeError::invalid(
                    "damping.ratios",
                    format!(
                        "one ratio per mode: {} given, but mode {} is used; give at least {} values or one `ratio`",
                        r.len(),
                        index + 1,
                        index + 1
                    ),
                )
            }),
            Damping::Rayleigh {
                mass_coefficient: a0,
                stiffness_coefficient: a1,
            } => Ok(a0 / (2.0 * omega) + a1 * omega / 2.0),
        }
    }
}

/// What an element belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementRole {
    /// Deck element of span `span` (0-based).
    Deck {
        /// Span index.
        span: usize,
    },
    /// Column element of pier `pier` (0-based, in file order of stations).
    Pier {
        /// Pier index.
        pier: usize,
    },
}

/// One element of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelElement {
    /// Node indices a, b.
    pub nodes: [usize; 2],
    /// The beam (geometry in the deck frame).
    pub beam: BeamElement,
    /// Deck or pier.
    pub role: ElementRole,
}

/// Track geometry on the deck section (eq. (7)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    /// ρ̃_t: track centre relative to the deck axis, section frame (m).
    pub offset_m: Vector3<f64>,
    /// Rail gauge (m).
    pub gauge_m: f64,
}

/// A finite-element bridge: nodes, elements, DOF numbering, track and damping.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeModel {
    /// Name from the file (or "bridge").
    pub name: String,
    /// Node positions in the deck frame (m). Deck nodes come first, by station.
    pub nodes: Vec<Vector3<f64>>,
    /// Stations s of the deck nodes (m), ascending; deck node i is node i.
    pub deck_stations_m: Vec<f64>,
    /// Elements; deck elements first, in station order (deck element i joins deck nodes i, i+1).
    pub elements: Vec<ModelElement>,
    /// Number of deck elements.
    pub n_deck_elements: usize,
    /// Free-DOF index of each nodal DOF (`None`: fixed).
    pub dof_map: Vec<[Option<usize>; 6]>,
    /// Number of free DOFs.
    pub n_free: usize,
    /// Span boundaries: stations of the span ends, length n_spans + 1.
    pub span_ends_m: Vec<f64>,
    /// EI of the deck for vertical bending per span: (x_start_m, E·Iy).
    pub vertical_ei_per_span: Vec<(f64, f64)>,
    /// Track.
    pub track: Track,
    /// Damping.
    pub damping: Damping,
    /// Inertial position of the deck origin (m).
    pub origin_m: Vector3<f64>,
    /// Rotation inertial → deck frame (rows: deck x, y, z axes in inertial components).
    pub frame: Matrix3<f64>,
}

const STATION_TOL_M: f64 = 1e-6;

/// Most beam elements a bridge model may have, deck and piers together (the
/// six-span viaduct of 300 m in 1 m elements has 300): a span or an element
/// length off by orders of magnitude is an error, not an allocation that
/// exhausts the memory.
pub const MAX_ELEMENTS: usize = 100_000;

/// Checks that `count` more elements, cut for key `key`, keep the model
/// within [`MAX_ELEMENTS`] (`so_far` are already there).
fn element_budget(key: &str, so_far: usize, count: f64) -> Result<(), FeError> {
    if so_far as f64 + count <= MAX_ELEMENTS as f64 {
        Ok(())
    } else {
        Err(FeError::invalid(
            key,
            format!(
                "at most {MAX_ELEMENTS} elements in the model, but these lengths make {:.3e}; \
                 use longer elements",
                so_far as f64 + count
            ),
        ))
    }
}

fn positive(key: &str, v: f64) -> Result<(), FeError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(FeError::invalid(
            key,
            format!("expected a positive finite number, found {v}"),
        ))
    }
}

fn section_props(name: &str, s: &SectionProperties) -> Result<SectionProperties, FeError> {
    let k = |f: &str| format!("sections.{name}.{f}");
    positive(&k("youngs_modulus_pa"), s.youngs_modulus_pa)?;
    positive(&k("shear_modulus_pa"), s.shear_modulus_pa)?;
    positive(&k("area_m2"), s.area_m2)?;
    positive(&k("iy_m4"), s.iy_m4)?;
    positive(&k("iz_m4"), s.iz_m4)?;
    positive(&k("torsion_constant_m4"), s.torsion_constant_m4)?;
    positive(&k("mass_kg_per_m"), s.mass_kg_per_m)?;
    positive(
        &k("polar_mass_moment_kg_m2_per_m"),
        s.polar_mass_moment_kg_m2_per_m,
    )?;
    Ok(*s)
}

fn lookup_section(file: &BridgeFile, key: &str, name: &str) -> Result<SectionProperties, FeError> {
    let spec = file.sections.get(name).ok_or_else(|| {
        let known: Vec<&str> = file.sections.keys().map(|s| s.as_str()).collect();
        FeError::invalid(
            key,
            format!(
                "section `{name}` is not defined; add a [sections.{name}] table (defined: {})",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ),
        )
    })?;
    section_props(name, spec)
}

impl BridgeModel {
    /// Parses a bridge file (TOML text) and builds the model.
    ///
    /// Errors name the key and what was expected: unknown keys, wrong types,
    /// missing section data, non-positive lengths or properties, supports off the
    /// deck nodes, and supports that leave a rigid-body motion free (a mechanism).
    pub fn from_toml_str(text: &str) -> Result<Self, FeError> {
        let file: BridgeFile =
            railbridge_schemas::params::from_toml_str(text).map_err(FeError::Parse)?;
        Self::from_file(&file)
    }

    /// Builds the model from a parsed bridge file.
    pub fn from_file(file: &BridgeFile) -> Result<Self, FeError> {
        let deck = &file.deck;
        if deck.spans_m.is_empty() {
            return Err(FeError::invalid(
                "deck.spans_m",
                "expected at least one span length",
            ));
        }
        for (i, &l) in deck.spans_m.iter().enumerate() {
            positive(&format!("deck.spans_m[{i}]"), l)?;
        }
        let h = deck.element_length_m.unwrap_or(1.0);
        positive("deck.element_length_m", h)?;
        let deck_count: f64 = deck
            .spans_m
            .iter()
            .map(|&l| ((l / h) - 1e-9).ceil().max(1.0))
            .sum();
        element_budget("deck.element_length_m", 0, deck_count)?;
        let span_sections: Vec<SectionProperties> = match (&deck.section, &deck.span_sections) {
            (Some(name), None) => {
                let s = lookup_section(file, "deck.section", name)?;
                vec![s; deck.spans_m.len()]
            }
            (None, Some(names)) => {
                if names.len() != deck.spans_m.len() {
                    return Err(FeError::invalid(
                        "deck.span_sections",
                        format!(
                            "one section name per span: {} spans but {} names",
                            deck.spans_m.len(),
                            names.len()
                        ),
                    ));
                }
                names
                    .iter()
                    .enumerate()
                    .map(|(i, n)| lookup_section(file, &format!("deck.span_sections[{i}]"), n))
                    .collect::<Result<_, _>>()?
            }
            (Some(_), Some(_)) => {
                return Err(FeError::invalid(
                    "deck.section",
                    "give either `section` (all spans) or `span_sections` (one per span), not both",
                ));
            }
            (None, None) => {
                return Err(FeError::invalid(
                    "deck.section",
                    "missing: name the deck section (`section = \"deck\"` with a [sections.deck] table) or give `span_sections`",
                ));
            }
        };
        // Deck frame in the inertial frame.
        let origin = Vector3::from(deck.origin_m.unwrap_or([0.0; 3]));
        if !origin.iter().all(|v| v.is_finite()) {
            return Err(FeError::invalid(
                "deck.origin_m",
                "expected three finite numbers",
            ));
        }
        let dir = Vector3::from(deck.direction.unwrap_or([1.0, 0.0, 0.0]));
        let frame = if dir.iter().all(|v| v.is_finite()) && dir.norm() > 0.0 {
            element_frame(Vector3::zeros(), dir).filter(|_| (dir.z / dir.norm()).abs() < 0.999)
        } else {
            None
        }
        .ok_or_else(|| {
            FeError::invalid(
                "deck.direction",
                "expected a non-zero, non-vertical direction vector, e.g. [1.0, 0.0, 0.0]",
            )
        })?;

        // Deck nodes and elements.
        let mut nodes = Vec::new();
        let mut stations = vec![0.0];
        nodes.push(Vector3::zeros());
        let mut elements = Vec::new();
        let mut span_ends = vec![0.0];
        let mut ei = Vec::new();
        let mut s0 = 0.0;
        for (span, (&l, sec)) in deck.spans_m.iter().zip(&span_sections).enumerate() {
            let n = ((l / h) - 1e-9).ceil().max(1.0) as usize;
            let le = l / n as f64;
            ei.push((s0, sec.youngs_modulus_pa * sec.iy_m4));
            for j in 1..=n {
                let s = if j == n { s0 + l } else { s0 + le * j as f64 };
                let a = nodes.len() - 1;
                stations.push(s);
                nodes.push(Vector3::new(s, 0.0, 0.0));
                elements.push(ModelElement {
                    nodes: [a, a + 1],
                    beam: BeamElement {
                        length_m: le,
                        rotation: Matrix3::identity(),
                        section: *sec,
                    },
                    role: ElementRole::Deck { span },
                });
            }
            s0 += l;
            span_ends.push(s0);
        }
        let n_deck_nodes = nodes.len();
        let n_deck_elements = elements.len();
        let total = s0;
        let find_node = |key: &str, s: f64| -> Result<usize, FeError> {
            if !s.is_finite() || s < -STATION_TOL_M || s > total + STATION_TOL_M {
                return Err(FeError::invalid(
                    key,
                    format!("station {s} m is off the deck; expected 0 ≤ s ≤ {total} m"),
                ));
            }
            let i = stations.partition_point(|&x| x < s - STATION_TOL_M);
            if i < stations.len() && (stations[i] - s).abs() <= STATION_TOL_M {
                Ok(i)
            } else {
                let lo = stations[i.saturating_sub(1)];
                let hi = stations[i.min(stations.len() - 1)];
                Err(FeError::invalid(
                    key,
                    format!(
                        "station {s} m is not a deck node (nearest nodes at {lo} m and {hi} m); supports and piers must be at nodes, e.g. at span ends"
                    ),
                ))
            }
        };

        // Constraints at deck nodes, and rows for the mechanism check.
        let mut fixed = vec![[false; 6]; n_deck_nodes];
        let mut restraint_rows: Vec<(usize, Dof)> = Vec::new();
        for (k, sup) in file.supports.iter().enumerate() {
            if sup.at_m.is_empty() {
                return Err(FeError::invalid(
                    format!("supports[{k}].at_m"),
                    "expected at least one station",
                ));
            }
            if sup.fixed.is_empty() {
                return Err(FeError::invalid(
                    format!("supports[{k}].fixed"),
                    "expected at least one of \"ux\", \"uy\", \"uz\", \"rx\", \"ry\", \"rz\"",
                ));
            }
            for (j, &s) in sup.at_m.iter().enumerate() {
                let node = find_node(&format!("supports[{k}].at_m[{j}]"), s)?;
                for &d in &sup.fixed {
                    fixed[node][d.index()] = true;
                    restraint_rows.push((node, d));
                }
            }
        }

        // Piers.
        let mut pier_nodes: Vec<(usize, usize, Vec<Dof>)> = Vec::new(); // (deck node, top node, ties)
        let mut pier_count = 0;
        let mut seen_pier_nodes = Vec::new();
        let mut pier_fixed: Vec<[bool; 6]> = Vec::new(); // for non-deck nodes
        for (k, p) in file.piers.iter().enumerate() {
            positive(&format!("piers[{k}].height_m"), p.height_m)?;
            let sec = lookup_section(file, &format!("piers[{k}].section"), &p.section)?;
            let hp = p.element_length_m.unwrap_or(h);
            positive(&format!("piers[{k}].element_length_m"), hp)?;
            let ties = p.connection.clone().unwrap_or_else(|| Dof::ALL.to_vec());
            if ties.is_empty() {
                return Err(FeError::invalid(
                    format!("piers[{k}].connection"),
                    "expected at least one tied DOF (the pier would carry nothing)",
                ));
            }
            if p.at_m.is_empty() {
                return Err(FeError::invalid(
                    format!("piers[{k}].at_m"),
                    "expected at least one station",
                ));
            }
            for (j, &s) in p.at_m.iter().enumerate() {
                let key = format!("piers[{k}].at_m[{j}]");
                let dn = find_node(&key, s)?;
                if seen_pier_nodes.contains(&dn) {
                    return Err(FeError::invalid(key, format!("a pier is already at {s} m")));
                }
                seen_pier_nodes.push(dn);
                let count = ((p.height_m / hp) - 1e-9).ceil().max(1.0);
                element_budget(
                    &format!("piers[{k}].element_length_m"),
                    elements.len(),
                    count,
                )?;
                let n = count as usize;
                let le = p.height_m / n as f64;
                let x = nodes[dn].x;
                let base = Vector3::new(x, 0.0, -p.height_m);
                let rotation = element_frame(base, Vector3::new(x, 0.0, 0.0)).ok_or_else(|| {
                    FeError::invalid(format!("piers[{k}].height_m"), "expected a positive height")
                })?;
                // Nodes from base (clamped) up to the top.
                let first = nodes.len();
                for i in 0..=n {
                    nodes.push(base + Vector3::new(0.0, 0.0, le * i as f64));
                    pier_fixed.push(if i == 0 { [true; 6] } else { [false; 6] });
                }
                for i in 0..n {
                    elements.push(ModelElement {
                        nodes: [first + i, first + i + 1],
                        beam: BeamElement {
                            length_m: le,
                            rotation,
                            section: sec,
                        },
                        role: ElementRole::Pier { pier: pier_count },
                    });
                }
                for &d in &ties {
                    restraint_rows.push((dn, d));
                }
                pier_nodes.push((dn, first + n, ties.clone()));
                pier_count += 1;
            }
        }

        // Mechanism check on the deck's rigid-body motions.
        check_mechanism(&nodes, total, &restraint_rows)?;

        // DOF numbering: deck nodes in order, then pier nodes; tied pier-top DOFs share the deck DOF.
        let mut dof_map = vec![[None; 6]; nodes.len()];
        let mut next = 0;
        for (node, f) in fixed.iter().enumerate() {
            for d in 0..6 {
                if !f[d] {
                    dof_map[node][d] = Some(next);
                    next += 1;
                }
            }
        }
        let top_ties: BTreeMap<usize, (usize, Vec<Dof>)> = pier_nodes
            .iter()
            .map(|(dn, top, ties)| (*top, (*dn, ties.clone())))
            .collect();
        for node in n_deck_nodes..nodes.len() {
            let f = pier_fixed[node - n_deck_nodes];
            for d in 0..6 {
                if f[d] {
                    continue;
                }
                if let Some((dn, ties)) = top_ties.get(&node)
                    && ties.iter().any(|t| t.index() == d)
                {
                    // Tied: same DOF as the deck node (fixed if the deck DOF is fixed).
                    dof_map[node][d] = dof_map[*dn][d];
                    continue;
                }
                dof_map[node][d] = Some(next);
                next += 1;
            }
        }

        let track = file.track.unwrap_or_default();
        if !track.lateral_offset_m.is_finite() {
            return Err(FeError::invalid(
                "track.lateral_offset_m",
                "expected a finite number",
            ));
        }
        if !track.vertical_offset_m.is_finite() {
            return Err(FeError::invalid(
                "track.vertical_offset_m",
                "expected a finite number",
            ));
        }
        positive("track.gauge_m", track.gauge_m)?;

        let damping = resolve_damping(file.damping.as_ref())?;

        Ok(Self {
            name: file.name.clone().unwrap_or_else(|| "bridge".to_string()),
            nodes,
            deck_stations_m: stations,
            elements,
            n_deck_elements,
            dof_map,
            n_free: next,
            span_ends_m: span_ends,
            vertical_ei_per_span: ei,
            track: Track {
                offset_m: Vector3::new(0.0, track.lateral_offset_m, track.vertical_offset_m),
                gauge_m: track.gauge_m,
            },
            damping,
            origin_m: origin,
            frame,
        })
    }

    /// Checks a number of modes asked of the model by a count, without any
    /// eigen solve: at least one, and at most the model's free DOFs (there are
    /// no more modes). The error names `key`.
    pub fn check_mode_count(&self, key: &str, modes: usize) -> Result<(), FeError> {
        if modes == 0 {
            return Err(FeError::invalid(key, "expected at least one mode, found 0"));
        }
        if modes > self.n_free {
            return Err(FeError::invalid(
                key,
                format!(
                    "expected at most {} modes (the free DOFs of the bridge model), found {modes}",
                    self.n_free
                ),
            ));
        }
        Ok(())
    }

    /// Total deck length (m).
    pub fn deck_length_m(&self) -> f64 {
        *self.span_ends_m.last().unwrap_or(&0.0)
    }

    /// The longest span (m).
    pub fn longest_span_m(&self) -> f64 {
        self.span_ends_m
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(0.0, f64::max)
    }

    /// Number of deck nodes.
    pub fn n_deck_nodes(&self) -> usize {
        self.deck_stations_m.len()
    }

    /// Free-DOF indices of element `e` (12 entries; `None` for fixed DOFs).
    pub fn element_dofs(&self, e: usize) -> [Option<usize>; 12] {
        let [a, b] = self.elements[e].nodes;
        let mut d = [None; 12];
        d[..6].copy_from_slice(&self.dof_map[a]);
        d[6..].copy_from_slice(&self.dof_map[b]);
        d
    }

    /// The deck element containing station s and the local coordinate ξ ∈ [0, 1].
    /// Errors when s is off the deck.
    pub fn locate(&self, s_m: f64) -> Result<(usize, f64), FeError> {
        let total = self.deck_length_m();
        if !s_m.is_finite() || s_m < -STATION_TOL_M || s_m > total + STATION_TOL_M {
            return Err(FeError::Request(format!(
                "deck station {s_m} m is off the deck (0 to {total} m)"
            )));
        }
        let s = s_m.clamp(0.0, total);
        let st = &self.deck_stations_m;
        let i = st.partition_point(|&x| x <= s).clamp(1, st.len() - 1) - 1;
        let xi = ((s - st[i]) / (st[i + 1] - st[i])).clamp(0.0, 1.0);
        Ok((i, xi))
    }
}

fn damped_ok(n: Option<usize>, ratios: Option<usize>) -> Result<(), FeError> {
    match (n, ratios) {
        (Some(0), _) => Err(FeError::invalid(
            "damping.damped_modes",
            "expected at least one damped mode",
        )),
        (Some(n), Some(r)) if n > r => Err(FeError::invalid(
            "damping.damped_modes",
            format!("{n} damped modes but {r} `ratios`: give one ratio per damped mode"),
        )),
        _ => Ok(()),
    }
}

fn resolve_damping(spec: Option<&DampingSpec>) -> Result<Damping, FeError> {
    let ratio_ok = |key: &str, z: f64| {
        if z.is_finite() && (0.0..1.0).contains(&z) {
            Ok(())
        } else {
            Err(FeError::invalid(
                key,
                format!("expected a damping ratio 0 ≤ ζ < 1 (e.g. 0.02 for 2 %), found {z}"),
            ))
        }
    };
    match spec {
        None => Ok(Damping::None),
        Some(DampingSpec::Modal {
            ratio,
            ratios,
            damped_modes,
        }) => match (ratio, ratios) {
            (Some(z), None) => {
                ratio_ok("damping.ratio", *z)?;
                damped_ok(*damped_modes, None)?;
                Ok(Damping::Modal {
                    ratios: vec![*z],
                    damped_modes: *damped_modes,
                })
            }
            (None, Some(r)) if !r.is_empty() => {
                for (i, &z) in r.iter().enumerate() {
                    ratio_ok(&format!("damping.ratios[{i}]"), z)?;
                }
                damped_ok(*damped_modes, Some(r.len()))?;
                Ok(Damping::Modal {
                    ratios: r.clone(),
                    damped_modes: *damped_modes,
                })
            }
            _ => Err(FeError::invalid(
                "damping",
                "kind = \"modal\" needs exactly one of `ratio` (all modes) or `ratios` (one per mode, non-empty)",
            )),
        },
        Some(DampingSpec::Rayleigh {
            frequencies_hz,
            ratios,
        }) => {
            for (i, &f) in frequencies_hz.iter().enumerate() {
                positive(&format!("damping.frequencies_hz[{i}]"), f)?;
            }
            for (i, &z) in ratios.iter().enumerate() {
                ratio_ok(&format!("damping.ratios[{i}]"), z)?;
            }
            let (w1, w2) = (
                2.0 * std::f64::consts::PI * frequencies_hz[0],
                2.0 * std::f64::consts::PI * frequencies_hz[1],
            );
            if (w1 - w2).abs() <= 1e-9 * w1.max(w2) {
                return Err(FeError::invalid(
                    "damping.frequencies_hz",
                    "expected two different frequencies",
                ));
            }
            // ζ = a0/(2ω) + a1 ω/2 at both frequencies.
            let det = (1.0 / (2.0 * w1)) * (w2 / 2.0) - (w1 / 2.0) * (1.0 / (2.0 * w2));
            let a0 = (ratios[0] * (w2 / 2.0) - (w1 / 2.0) * ratios[1]) / det;
            let a1 = ((1.0 / (2.0 * w1)) * ratios[1] - ratios[0] * (1.0 / (2.0 * w2))) / det;
            if a0 < 0.0 || a1 < 0.0 {
                return Err(FeError::invalid(
                    "damping.ratios",
                    format!(
                        "these ratios give a negative Rayleigh coefficient (a0 = {a0:.3e}, a1 = {a1:.3e}); expected ζ₁, ζ₂ with ζ₂/ζ₁ between f₁/f₂ and f₂/f₁"
                    ),
                ));
            }
            Ok(Damping::Rayleigh {
                mass_coefficient: a0,
                stiffness_coefficient: a1,
            })
        }
    }
}

/// Rigid-body motions of the deck: (t, w) with u = t + w × (x − c), θ = w, c the
/// deck midpoint. Each restraint row (node, dof) requires that component to be 0.
/// The structure is a mechanism iff these rows leave a non-zero (t, w) free.
fn check_mechanism(
    nodes: &[Vector3<f64>],
    deck_length: f64,
    rows: &[(usize, Dof)],
) -> Result<(), FeError> {
    let c = Vector3::new(deck_length / 2.0, 0.0, 0.0);
    let scale = (deck_length / 2.0).max(1.0); // rotations scaled to displacements
    let mut a = DMatrix::<f64>::zeros(rows.len().max(6), 6);
    for (r, &(node, dof)) in rows.iter().enumerate() {
        let x = nodes[node] - c;
        for k in 0..6 {
            let mut t = Vector3::zeros();
            let mut w = Vector3::zeros();
            if k < 3 {
                t[k] = 1.0;
            } else {
                w[k - 3] = 1.0 / scale;
            }
            let u = t + w.cross(&x);
            let comp = [u.x, u.y, u.z, w.x, w.y, w.z];
            a[(r, k)] = comp[dof.index()];
        }
    }
    let svd = a.svd(false, true);
    let v_t = svd.v_t.expect("requested");
    let smax = svd.singular_values.max();
    let names = [
        "translation along x (longitudinal)",
        "translation along y (lateral)",
        "translation along z (vertical)",
        "rotation about the deck axis x (torsion)",
        "rotation about the lateral axis y",
        "rotation about the vertical axis z",
    ];
    let mut free = Vec::new();
    for (i, &sv) in svd.singular_values.iter().enumerate() {
        if sv <= 1e-9 * smax.max(1e-300) || smax == 0.0 {
            let v = v_t.row(i);
            let big = v.iter().map(|x| x.abs()).fold(0.0, f64::max);
            let parts: Vec<&str> = (0..6)
                .filter(|&k| v[k].abs() > 0.2 * big)
                .map(|k| names[k])
                .collect();
            free.push(parts.join(" combined with "));
        }
    }
    if free.is_empty() {
        Ok(())
    } else {
        Err(FeError::Mechanism {
            motion: free.join("; "),
        })
    }
}
