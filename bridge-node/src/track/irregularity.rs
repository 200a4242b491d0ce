//! Track irregularities: lateral alignment, vertical level, cross level and
//! gauge along the track, generated from a power spectral density or read
//! from a file, with the target and realised spectra.
//!
//! ## Components (all in m, functions of the world x along the track)
//!
//! - **alignment** a(x): lateral deviation of the track centre line (y, to the left);
//! - **level** v(x): vertical deviation of the track centre line (z, up);
//! - **cross level** c(x) = z_left − z_right: the difference of the rail heights;
//! - **gauge** g(x): the deviation of the gauge from its nominal value.
//!
//! So the left rail is at (a + g/2, v + c/2) and the right rail at
//! (a − g/2, v − c/2) from its nominal place. The contact node applies them
//! per wheel; this module only produces them.
//!
//! ## Spectra (one-sided, in the wavenumber Ω = 2π/λ, rad/m)
//!
//! A one-sided PSD S(Ω) (m²/(rad/m)) has the variance σ² = ∫₀^∞ S dΩ.
//!
//! **FRA** classes 1–6 (US Federal Railroad Administration; Hamid & Yang,
//! *Analytical description of track geometry variations*, 1981, as given by
//! Garg & Dukkipati, *Dynamics of Railway Vehicle Systems*, 1984, and
//! reproduced throughout the vehicle–track literature), k = 0.25,
//! Ω_c = 0.8245 rad/m, Ω_s = 0.6046 rad/m, A in cm² rad/m (S in cm²/(rad/m),
//! converted here to m²/(rad/m)):
//!
//! - level S = k A_v Ω_c² / [Ω² (Ω² + Ω_c²)], alignment the same with A_a;
//! - cross level and gauge S = 4 k A_v Ω_c² / [(Ω² + Ω_c²)(Ω² + Ω_s²)];
//!
//! | class | 1 | 2 | 3 | 4 | 5 | 6 |
//! |---|---|---|---|---|---|---|
//! | A_v | 1.2107 | 1.0181 | 0.6816 | 0.5376 | 0.2095 | 0.0339 |
//! | A_a | 3.3634 | 1.2107 | 0.4128 | 0.3027 | 0.0762 | 0.0339 |
//!
//! **ORE B176** low and high disturbance (ORE/ERRI committee B176, *Bogies
//! with steered or steering wheelsets*, Report 3, 1989; the spectra European
//! high-speed studies use, reproduced e.g. in Zhai, *Vehicle–Track Coupled
//! Dynamics*, 2020), Ω_c = 0.8246, Ω_r = 0.0206, Ω_s = 0.4380 rad/m, A in m rad:
//!
//! - level S = A_v Ω_c² / [(Ω² + Ω_r²)(Ω² + Ω_c²)], alignment the same with A_a;
//! - cross level (the angle's spectrum A_v b⁻² Ω_c² Ω² / [(Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²)]
//!   times (2b)², b the half distance of the rails, for the height difference)
//!   S = 4 A_v Ω_c² Ω² / [(Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²)];
//! - gauge S = A_g Ω_c² Ω² / [(Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²)];
//!
//! | level | A_a | A_v | A_g |
//! |---|---|---|---|
//! | low | 2.119e-7 | 4.032e-7 | 0.532e-7 |
//! | high | 6.125e-7 | 10.80e-7 | 1.032e-7 |
//!
//! (The tables were transcribed from those reproductions; the primary reports
//! were not available to check them against.)
//!
//! ## The generator (deterministic, reproducible)
//!
//! Over N samples x_n = x₀ + nΔx (n = 0 … N − 1, the range
//! [`IrregularityConfig::x_start_m`] to `x_end_m` at `spacing_m`), the
//! record length is L = NΔx and the wavenumbers are the Fourier bins
//! Ω_k = 2πk/L, ΔΩ = 2π/L, that lie in the band [2π/λ_max, 2π/λ_min]. Each
//! component is the sum of cosines with random phases (Shinozuka's spectral
//! representation)
//!
//! z(x_n) = Σ_k √(2 S(Ω_k) ΔΩ) cos(Ω_k (x_n − x₀) + φ_k),
//!
//! whose variance is Σ_k S(Ω_k) ΔΩ, the band's integral of S. The phases φ_k
//! are 2π u_k with u_k uniform in [0, 1): the 53 high bits of SplitMix64
//! (Steele, Lea & Flood 2014, the generator of Vigna's reference code) seeded
//! with `seed`, drawn for every bin of the alignment, then the level, the
//! cross level and the gauge. The same seed gives the same samples bit for bit.
//! The amplitudes are deterministic, so every bin's realised power is its
//! target's: no averaging over realisations is needed for the spectrum to
//! match (the record is one period of the sum).
//!
//! ## Fading in and out
//!
//! With `fade_m` = f > 0 every component is multiplied by the raised cosine
//! w = ½ (1 − cos(π d/f)) where d < f is the distance to the nearer end of
//! the range (w = 1 elsewhere; [`Realisation::fade`]), for generated and read
//! irregularities alike. The track then enters and leaves its irregular part
//! without a step: a coupled run whose wheelsets stand ahead of the range at
//! t₀ starts in equilibrium on a perfect track. The realised spectrum is the
//! one of the faded samples.
//!
//! `components` keeps only the components listed (for example
//! `["alignment", "level", "gauge"]`): the others are set to zero in the
//! samples and in the target spectrum, generated or read alike.
//!
//! ## The realised spectrum
//!
//! [`Realisation::realised_psd`] is the periodogram of uniformly spaced samples,
//! S(Ω) = (Δx / πN) |Σ_n z_n e^{−iΩ(x_n − x₀)}|², whose bins sum to the
//! samples' mean square (Parseval). At the generator's bins it returns the
//! target values to rounding.
//!
//! ## File format
//!
//! CSV with the header `x_m,alignment_m,level_m,cross_level_m,gauge_m`, one
//! row per point, x strictly increasing ([`Realisation::from_csv`],
//! [`Realisation::to_csv`]). Between the points the values are linear; outside
//! the range they are zero ([`Realisation::at`]).

use railbridge_schemas::files::{FileReader, SectionError};
use railbridge_schemas::params::ParamError;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt::Write as _;

/// The header of an irregularity file.
pub const CSV_HEADER: &str = "x_m,alignment_m,level_m,cross_level_m,gauge_m";

/// One component of the irregularities (module docs); in case files
/// `"alignment"`, `"level"`, `"cross_level"`, `"gauge"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    /// Lateral alignment of the track centre line.
    Alignment,
    /// Vertical level of the track centre line.
    Level,
    /// Cross level z_left − z_right.
    CrossLevel,
    /// Gauge deviation from nominal.
    Gauge,
}

impl Component {
    /// The four components, in file order.
    pub const ALL: [Component; 4] = [
        Component::Alignment,
        Component::Level,
        Component::CrossLevel,
        Component::Gauge,
    ];

    /// The name used in files (`alignment`, `level`, `cross_level`, `gauge`).
    pub fn name(self) -> &'static str {
        match self {
            Component::Alignment => "alignment",
            Component::Level => "level",
            Component::CrossLevel => "cross_level",
            Component::Gauge => "gauge",
        }
    }
}

/// A spectrum of the module docs, as written in a case: `"fra-1"` … `"fra-6"`,
/// `"ore-b176-low"`, `"ore-b176-high"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Spectrum {
    /// FRA class 1.
    #[serde(rename = "fra-1")]
    Fra1,
    /// FRA class 2.
    #[serde(rename = "fra-2")]
    Fra2,
    /// FRA class 3.
    #[serde(rename = "fra-3")]
    Fra3,
    /// FRA class 4.
    #[serde(rename = "fra-4")]
    Fra4,
    /// FRA class 5.
    #[serde(rename = "fra-5")]
    Fra5,
    /// FRA class 6 (the best FRA class).
    #[serde(rename = "fra-6")]
    Fra6,
    /// ORE B176, low disturbance.
    #[serde(rename = "ore-b176-low")]
    OreB176Low,
    /// ORE B176, high disturbance.
    #[serde(rename = "ore-b176-high")]
    OreB176High,
}

/// FRA: k, Ω_c, Ω_s (rad/m).
const FRA_K: f64 = 0.25;
const FRA_OMEGA_C: f64 = 0.8245;
const FRA_OMEGA_S: f64 = 0.6046;
/// FRA (A_v, A_a) per class 1–6, cm² rad/m.
const FRA_A: [(f64, f64); 6] = [
    (1.2107, 3.3634),
    (1.0181, 1.2107),
    (0.6816, 0.4128),
    (0.5376, 0.3027),
    (0.2095, 0.0762),
    (0.0339, 0.0339),
];
/// cm² → m².
const CM2: f64 = 1e-4;
/// ORE B176: Ω_c, Ω_r, Ω_s (rad/m).
const ORE_OMEGA_C: f64 = 0.8246;
const ORE_OMEGA_R: f64 = 0.0206;
const ORE_OMEGA_S: f64 = 0.4380;
/// ORE B176 (A_a, A_v, A_g), m rad: low, high.
const ORE_A: [(f64, f64, f64); 2] = [
    (2.119e-7, 4.032e-7, 0.532e-7),
    (6.125e-7, 10.80e-7, 1.032e-7),
];

impl Spectrum {
    /// Every spectrum, FRA 1–6 then ORE low and high.
    pub const ALL: [Spectrum; 8] = [
        Spectrum::Fra1,
        Spectrum::Fra2,
        Spectrum::Fra3,
        Spectrum::Fra4,
        Spectrum::Fra5,
        Spectrum::Fra6,
        Spectrum::OreB176Low,
        Spectrum::OreB176High,
    ];

    /// The one-sided PSD of `component` at the wavenumber `omega_rad_per_m`
    /// (m²/(rad/m)), by the formulas of the module docs.
    pub fn psd(self, component: Component, omega_rad_per_m: f64) -> f64 {
        let w2 = omega_rad_per_m * omega_rad_per_m;
        let fra = |class: usize| {
            let (av, aa) = FRA_A[class];
            let c2 = FRA_OMEGA_C * FRA_OMEGA_C;
            let s2 = FRA_OMEGA_S * FRA_OMEGA_S;
            CM2 * match component {
                Component::Level => FRA_K * av * c2 / (w2 * (w2 + c2)),
                Component::Alignment => FRA_K * aa * c2 / (w2 * (w2 + c2)),
                Component::CrossLevel | Component::Gauge => {
                    4.0 * FRA_K * av * c2 / ((w2 + c2) * (w2 + s2))
                }
            }
        };
        let ore = |level: usize| {
            let (aa, av, ag) = ORE_A[level];
            let c2 = ORE_OMEGA_C * ORE_OMEGA_C;
            let r2 = ORE_OMEGA_R * ORE_OMEGA_R;
            let s2 = ORE_OMEGA_S * ORE_OMEGA_S;
            match component {
                Component::Level => av * c2 / ((w2 + r2) * (w2 + c2)),
                Component::Alignment => aa * c2 / ((w2 + r2) * (w2 + c2)),
                Component::CrossLevel => 4.0 * av * c2 * w2 / ((w2 + r2) * (w2 + c2) * (w2 + s2)),
                Component::Gauge => ag * c2 * w2 / ((w2 + r2) * (w2 + c2) * (w2 + s2)),
            }
        };
        match self {
            Spectrum::Fra1 => fra(0),
            Spectrum::Fra2 => fra(1),
            Spectrum::Fra3 => fra(2),
            Spectrum::Fra4 => fra(3),
            Spectrum::Fra5 => fra(4),
            Spectrum::Fra6 => fra(5),
            Spectrum::OreB176Low => ore(0),
            Spectrum::OreB176High => ore(1),
        }
    }
}

fn default_wavelength_min() -> f64 {
    3.0
}
fn default_wavelength_max() -> f64 {
    70.0
}
fn default_spacing() -> f64 {
    0.25
}

/// The `[track.irregularities]` table: a spectrum to generate from, or a
/// file to read (exactly one of `spectrum` and `file`).
///
/// ```toml
/// [track.irregularities]
/// spectrum = "ore-b176-low"   # "fra-1" … "fra-6", "ore-b176-low", "ore-b176-high"; or
/// # file = "irregularities.csv"  (x_m,alignment_m,level_m,cross_level_m,gauge_m)
/// seed = 7                    # default 0
/// wavelength_min_m = 3.0      # default 3
/// wavelength_max_m = 70.0     # default 70
/// x_start_m = -50.0           # the range generated (required with `spectrum`)
/// x_end_m = 350.0
/// spacing_m = 0.25            # default 0.25
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IrregularityConfig {
    /// The spectrum to generate from (module docs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spectrum: Option<Spectrum>,
    /// An irregularity file (CSV of the module docs), as written in the case
    /// (relative to the case file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Seed of the phases. Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Shortest wavelength generated (m). Default 3.
    #[serde(default = "default_wavelength_min")]
    pub wavelength_min_m: f64,
    /// Longest wavelength generated (m). Default 70.
    #[serde(default = "default_wavelength_max")]
    pub wavelength_max_m: f64,
    /// First x of the generated range (m, world x).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_start_m: Option<f64>,
    /// Last x of the generated range (m, world x).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_end_m: Option<f64>,
    /// Spacing of the generated samples (m). Default 0.25.
    #[serde(default = "default_spacing")]
    pub spacing_m: f64,
    /// Length of the raised-cosine fade at each end of the range (m, ≥ 0;
    /// module docs, "Fading in and out"). Default 0: no fade.
    #[serde(default)]
    pub fade_m: f64,
    /// The components applied (module docs, "Fading in and out"); the others
    /// are zero, in the samples and in both spectra. Default: all four.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub components: Option<Vec<Component>>,
}

/// The four components on a common grid of x (m each).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Realisation {
    /// x of each point (m), strictly increasing.
    pub x_m: Vec<f64>,
    /// Lateral alignment (m).
    pub alignment_m: Vec<f64>,
    /// Vertical level (m).
    pub level_m: Vec<f64>,
    /// Cross level z_left − z_right (m).
    pub cross_level_m: Vec<f64>,
    /// Gauge deviation from nominal (m).
    pub gauge_m: Vec<f64>,
}

/// A value per wavenumber for each component (m²/(rad/m)).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ComponentPsd {
    /// Alignment.
    pub alignment: Vec<f64>,
    /// Level.
    pub level: Vec<f64>,
    /// Cross level.
    pub cross_level: Vec<f64>,
    /// Gauge.
    pub gauge: Vec<f64>,
}

impl ComponentPsd {
    /// The values of `component`.
    pub fn of(&self, component: Component) -> &[f64] {
        match component {
            Component::Alignment => &self.alignment,
            Component::Level => &self.level,
            Component::CrossLevel => &self.cross_level,
            Component::Gauge => &self.gauge,
        }
    }

    fn of_mut(&mut self, component: Component) -> &mut Vec<f64> {
        match component {
            Component::Alignment => &mut self.alignment,
            Component::Level => &mut self.level,
            Component::CrossLevel => &mut self.cross_level,
            Component::Gauge => &mut self.gauge,
        }
    }
}

/// Target and realised one-sided PSDs on a wavenumber grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PsdTable {
    /// The grid Ω (rad/m), increasing.
    pub wavenumber_rad_per_m: Vec<f64>,
    /// The spectrum's values (none for a file).
    pub target: Option<ComponentPsd>,
    /// The periodogram of the samples.
    pub realised: ComponentPsd,
}

impl PsdTable {
    /// CSV text: `wavenumber_rad_per_m`, then for each component its target
    /// and realised PSD (`alignment_target_m2_per_rad_per_m`,
    /// `alignment_realised_m2_per_rad_per_m`, …); target cells are empty
    /// without a spectrum.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("wavenumber_rad_per_m");
        for c in Component::ALL {
            let _ = write!(
                s,
                ",{0}_target_m2_per_rad_per_m,{0}_realised_m2_per_rad_per_m",
                c.name()
            );
        }
        s.push('\n');
        for (i, w) in self.wavenumber_rad_per_m.iter().enumerate() {
            let _ = write!(s, "{w:.9e}");
            for c in Component::ALL {
                match &self.target {
                    Some(t) => {
                        let _ = write!(s, ",{:.9e}", t.of(c)[i]);
                    }
                    None => s.push(','),
                }
                let _ = write!(s, ",{:.9e}", self.realised.of(c)[i]);
            }
            s.push('\n');
        }
        s
    }
}

/// The irregularities of a case: the samples and their spectra.
#[derive(Debug, Clone, PartialEq)]
pub struct Irregularities {
    /// The samples.
    pub realisation: Realisation,
    /// Target (generated only) and realised PSDs; `None` for a file whose
    /// points are not uniformly spaced.
    pub psd: Option<PsdTable>,
}

/// SplitMix64 (module docs): a 64-bit state advanced by the golden-ratio
/// increment and mixed.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in [0, 1): the 53 high bits over 2⁵³.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Samples e^{i(Ω ξ_n + φ)} at ξ_n = nΔx for n = 0 … N − 1 into `f(n, cos, sin)`,
/// by rotation with an exact restart every 256 samples (the rounding of the
/// recurrence stays ~256 ε).
fn for_each_phasor(omega: f64, phase: f64, dx: f64, n: usize, mut f: impl FnMut(usize, f64, f64)) {
    let (ws, wc) = (omega * dx).sin_cos();
    let mut i = 0;
    while i < n {
        let (mut s, mut c) = (omega * (i as f64) * dx + phase).sin_cos();
        let end = (i + 256).min(n);
        for j in i..end {
            f(j, c, s);
            let cn = c * wc - s * ws;
            s = s * wc + c * ws;
            c = cn;
        }
        i = end;
    }
}

impl Realisation {
    /// The values of `component`.
    pub fn of(&self, component: Component) -> &[f64] {
        match component {
            Component::Alignment => &self.alignment_m,
            Component::Level => &self.level_m,
            Component::CrossLevel => &self.cross_level_m,
            Component::Gauge => &self.gauge_m,
        }
    }

    fn of_mut(&mut self, component: Component) -> &mut Vec<f64> {
        match component {
            Component::Alignment => &mut self.alignment_m,
            Component::Level => &mut self.level_m,
            Component::CrossLevel => &mut self.cross_level_m,
            Component::Gauge => &mut self.gauge_m,
        }
    }

    /// Sets every component not in `components` to zero (`None`: keeps all).
    pub fn keep(&mut self, components: Option<&[Component]>) {
        let Some(list) = components else { return };
        for c in Component::ALL {
            if !list.contains(&c) {
                self.of_mut(c).iter_mut().for_each(|v| *v = 0.0);
            }
        }
    }

    /// Multiplies every component by the raised-cosine window of the module
    /// docs ("Fading in and out"): `fade_m` at each end of the range; nothing
    /// for `fade_m` = 0. A range shorter than two fades is faded from both
    /// ends, and the window is the smaller of the two.
    pub fn fade(&mut self, fade_m: f64) {
        let (Some(&first), Some(&last)) = (self.x_m.first(), self.x_m.last()) else {
            return;
        };
        if fade_m <= 0.0 {
            return;
        }
        for (n, &x) in self.x_m.iter().enumerate() {
            let d = (x - first).min(last - x);
            if d >= fade_m {
                continue;
            }
            let w = 0.5 * (1.0 - (PI * d / fade_m).cos());
            for c in [
                &mut self.alignment_m,
                &mut self.level_m,
                &mut self.cross_level_m,
                &mut self.gauge_m,
            ] {
                c[n] *= w;
            }
        }
    }

    /// The four components at world x (m): [alignment, level, cross level,
    /// gauge], linear between the points, zero outside their range.
    pub fn at(&self, x_m: f64) -> [f64; 4] {
        let xs = &self.x_m;
        if xs.is_empty() || !(x_m >= xs[0] && x_m <= xs[xs.len() - 1]) {
            return [0.0; 4];
        }
        let i = xs
            .partition_point(|&x| x <= x_m)
            .clamp(1, xs.len().max(2) - 1)
            - 1;
        if xs.len() == 1 {
            return Component::ALL.map(|c| self.of(c)[0]);
        }
        let t = (x_m - xs[i]) / (xs[i + 1] - xs[i]);
        Component::ALL.map(|c| {
            let v = self.of(c);
            v[i] + t * (v[i + 1] - v[i])
        })
    }

    /// Generates the four components of `spectrum` over `n` samples from `x0_m`
    /// at `dx_m`, in the band `omega_min`…`omega_max` (rad/m), with phases from
    /// `seed` (module docs). Also returns the bins Ω_k used.
    fn generate(
        spectrum: Spectrum,
        seed: u64,
        x0_m: f64,
        dx_m: f64,
        n: usize,
        omega_min: f64,
        omega_max: f64,
    ) -> (Self, Vec<f64>) {
        let length = n as f64 * dx_m;
        let d_omega = 2.0 * PI / length;
        let k_lo = (omega_min / d_omega * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        let k_hi = (omega_max / d_omega * (1.0 + 1e-12)).floor() as usize;
        let bins: Vec<f64> = (k_lo..=k_hi).map(|k| k as f64 * d_omega).collect();
        let mut rng = SplitMix64::new(seed);
        let mut out = Realisation {
            x_m: (0..n).map(|i| x0_m + i as f64 * dx_m).collect(),
            ..Default::default()
        };
        for c in Component::ALL {
            let phases: Vec<f64> = bins.iter().map(|_| 2.0 * PI * rng.next_f64()).collect();
            let z = out.of_mut(c);
            *z = vec![0.0; n];
            for (&omega, &phase) in bins.iter().zip(&phases) {
                let amplitude = (2.0 * spectrum.psd(c, omega) * d_omega).sqrt();
                for_each_phasor(omega, phase, dx_m, n, |j, cos, _| z[j] += amplitude * cos);
            }
        }
        (out, bins)
    }

    /// The uniform spacing Δx of the points, if they are uniformly spaced
    /// (every step within 1e-6 Δx of the mean step) and there are at least two.
    pub fn uniform_spacing_m(&self) -> Option<f64> {
        let n = self.x_m.len();
        if n < 2 {
            return None;
        }
        let dx = (self.x_m[n - 1] - self.x_m[0]) / (n - 1) as f64;
        self.x_m
            .windows(2)
            .all(|w| ((w[1] - w[0]) - dx).abs() <= 1e-6 * dx)
            .then_some(dx)
    }

    /// The periodogram of each component at the wavenumbers `omegas` (rad/m)
    /// (module docs): (Δx / πN) |Σ z_n e^{−iΩ(x_n − x₀)}|². The points must be
    /// uniformly spaced ([`Self::uniform_spacing_m`]).
    pub fn realised_psd(&self, omegas: &[f64]) -> Result<ComponentPsd, ParamError> {
        let dx = self.uniform_spacing_m().ok_or_else(|| {
            ParamError::message(
                "the realised spectrum needs at least two uniformly spaced points (x_m)",
            )
        })?;
        let n = self.x_m.len();
        let scale = dx / (PI * n as f64);
        let mut out = ComponentPsd::default();
        for c in Component::ALL {
            let z = self.of(c);
            let values = omegas
                .iter()
                .map(|&omega| {
                    let (mut re, mut im) = (0.0, 0.0);
                    for_each_phasor(omega, 0.0, dx, n, |j, cos, sin| {
                        re += z[j] * cos;
                        im -= z[j] * sin;
                    });
                    scale * (re * re + im * im)
                })
                .collect();
            *out.of_mut(c) = values;
        }
        Ok(out)
    }

    /// The Fourier bins Ω_k = 2πk/(NΔx) of uniformly spaced points in the band
    /// `omega_min`…`omega_max` (rad/m), k ≥ 1 and below the Nyquist bin N/2.
    pub fn bins_in(&self, omega_min: f64, omega_max: f64) -> Vec<f64> {
        let Some(dx) = self.uniform_spacing_m() else {
            return Vec::new();
        };
        let n = self.x_m.len();
        let d_omega = 2.0 * PI / (n as f64 * dx);
        (1..n.div_ceil(2))
            .map(|k| k as f64 * d_omega)
            .filter(|&w| w >= omega_min * (1.0 - 1e-12) && w <= omega_max * (1.0 + 1e-12))
            .collect()
    }

    /// Reads an irregularity file (module docs). Errors name the line.
    pub fn from_csv(text: &str) -> Result<Self, ParamError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(ParamError::message(format!(
                "the file is empty; expected the header `{CSV_HEADER}` and rows"
            )));
        };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        if names != CSV_HEADER.split(',').collect::<Vec<_>>() {
            return Err(ParamError::message(format!(
                "line 1: expected the header `{CSV_HEADER}`, found `{}`",
                header.trim()
            )));
        }
        let mut out = Realisation::default();
        for (i, line) in lines {
            let at = i + 1;
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != 5 {
                return Err(ParamError::message(format!(
                    "line {at}: expected 5 values ({CSV_HEADER}), found {}",
                    cells.len()
                )));
            }
            let mut v = [0.0; 5];
            for (j, (cell, name)) in cells.iter().zip(CSV_HEADER.split(',')).enumerate() {
                v[j] = cell
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        ParamError::message(format!(
                            "line {at}, column `{name}`: expected a finite number, found `{cell}`"
                        ))
                    })?;
            }
            if let Some(&last) = out.x_m.last()
                && v[0] <= last
            {
                return Err(ParamError::message(format!(
                    "line {at}, column `x_m`: expected x to increase, found {} after {last}",
                    v[0]
                )));
            }
            out.x_m.push(v[0]);
            out.alignment_m.push(v[1]);
            out.level_m.push(v[2]);
            out.cross_level_m.push(v[3]);
            out.gauge_m.push(v[4]);
        }
        if out.x_m.len() < 2 {
            return Err(ParamError::message(
                "expected at least two rows of values after the header",
            ));
        }
        Ok(out)
    }

    /// The samples as an irregularity file (module docs), 12 significant digits.
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(64 * (self.x_m.len() + 1));
        s.push_str(CSV_HEADER);
        s.push('\n');
        for i in 0..self.x_m.len() {
            let _ = writeln!(
                s,
                "{:.6},{:.11e},{:.11e},{:.11e},{:.11e}",
                self.x_m[i],
                self.alignment_m[i],
                self.level_m[i],
                self.cross_level_m[i],
                self.gauge_m[i]
            );
        }
        s
    }
}

impl IrregularityConfig {
    /// A configuration generating `spectrum` over `x_start_m`…`x_end_m` with
    /// the default band (3–70 m), spacing (0.25 m) and seed 0.
    pub fn generated(spectrum: Spectrum, x_start_m: f64, x_end_m: f64) -> Self {
        Self {
            spectrum: Some(spectrum),
            file: None,
            seed: 0,
            wavelength_min_m: default_wavelength_min(),
            wavelength_max_m: default_wavelength_max(),
            x_start_m: Some(x_start_m),
            x_end_m: Some(x_end_m),
            spacing_m: default_spacing(),
            fade_m: 0.0,
            components: None,
        }
    }

    /// Whether component `c` is applied (`components`; all by default).
    pub fn keeps(&self, c: Component) -> bool {
        self.components
            .as_ref()
            .is_none_or(|list| list.contains(&c))
    }

    /// The band [2π/λ_max, 2π/λ_min] (rad/m).
    pub fn band_rad_per_m(&self) -> (f64, f64) {
        (
            2.0 * PI / self.wavelength_max_m,
            2.0 * PI / self.wavelength_min_m,
        )
    }

    /// Checks the table without generating anything: exactly one of
    /// `spectrum` and `file`; 0 < λ_min < λ_max; with a spectrum, a range
    /// x_start < x_end at least λ_max long, a spacing below λ_min/2 and at
    /// most 10⁷ samples. The error names the key.
    pub fn check(&self) -> Result<(), ParamError> {
        match (&self.spectrum, &self.file) {
            (Some(_), Some(_)) => {
                return Err(ParamError::key(
                    "file",
                    "give either `spectrum` (generated) or `file` (read), not both",
                ));
            }
            (None, None) => {
                return Err(ParamError::key(
                    "spectrum",
                    "expected a spectrum (\"fra-1\" … \"fra-6\", \"ore-b176-low\", \"ore-b176-high\") or a `file`",
                ));
            }
            _ => {}
        }
        let (lo, hi) = (self.wavelength_min_m, self.wavelength_max_m);
        if !(lo.is_finite() && lo > 0.0) {
            return Err(ParamError::key(
                "wavelength_min_m",
                format!("expected a positive wavelength, found {lo}"),
            ));
        }
        if !(hi.is_finite() && hi > lo) {
            return Err(ParamError::key(
                "wavelength_max_m",
                format!("expected a wavelength above wavelength_min_m = {lo} m, found {hi}"),
            ));
        }
        let fade = self.fade_m;
        if !(fade.is_finite() && fade >= 0.0) {
            return Err(ParamError::key(
                "fade_m",
                format!("expected a finite length ≥ 0 (m), found {fade}"),
            ));
        }
        let half_range = match (self.x_start_m, self.x_end_m) {
            (Some(a), Some(b)) => 0.5 * (b - a),
            _ => f64::INFINITY,
        };
        if half_range.is_finite() && half_range > 0.0 && fade > half_range {
            return Err(ParamError::key(
                "fade_m",
                format!(
                    "expected at most half the range x_start_m..x_end_m ({half_range} m): \
                     longer fades from both ends would leave no stretch at full amplitude, found {fade}"
                ),
            ));
        }
        if self.components.as_ref().is_some_and(|c| c.is_empty()) {
            return Err(ParamError::key(
                "components",
                "expected at least one of \"alignment\", \"level\", \"cross_level\", \"gauge\" (or no key: all four)",
            ));
        }
        if self.spectrum.is_none() {
            return Ok(());
        }
        let dx = self.spacing_m;
        if !(dx.is_finite() && dx > 0.0 && 2.0 * dx < lo) {
            return Err(ParamError::key(
                "spacing_m",
                format!(
                    "expected a positive spacing below half the shortest wavelength ({} m), found {dx}",
                    0.5 * lo
                ),
            ));
        }
        let x0 = self.x_start_m.ok_or_else(|| {
            ParamError::key(
                "x_start_m",
                "expected the first x of the generated range (m)",
            )
        })?;
        let x1 = self.x_end_m.ok_or_else(|| {
            ParamError::key("x_end_m", "expected the last x of the generated range (m)")
        })?;
        if !x0.is_finite() {
            return Err(ParamError::key(
                "x_start_m",
                format!("expected a finite x, found {x0}"),
            ));
        }
        if !(x1.is_finite() && x1 - x0 >= hi) {
            return Err(ParamError::key(
                "x_end_m",
                format!(
                    "expected a range at least wavelength_max_m = {hi} m long, from x_start_m = {x0} m; found {x1}"
                ),
            ));
        }
        if (x1 - x0) / dx > 1e7 {
            return Err(ParamError::key(
                "spacing_m",
                format!(
                    "{} samples over {x0}…{x1} m; expected at most 10⁷ (a larger spacing)",
                    ((x1 - x0) / dx) as u64
                ),
            ));
        }
        Ok(())
    }

    /// The irregularities: generated from the spectrum, or read from
    /// `file_text` (the text of `file`, which the caller reads), with their
    /// spectra on the Fourier bins of the band (module docs).
    pub fn realise(&self, file_text: Option<&str>) -> Result<Irregularities, ParamError> {
        self.check()?;
        let (omega_min, omega_max) = self.band_rad_per_m();
        match self.spectrum {
            Some(spectrum) => {
                let (x0, x1) = (self.x_start_m.unwrap_or(0.0), self.x_end_m.unwrap_or(0.0));
                let n = ((x1 - x0) / self.spacing_m + 1e-9).floor() as usize + 1;
                let (mut realisation, bins) = Realisation::generate(
                    spectrum,
                    self.seed,
                    x0,
                    self.spacing_m,
                    n,
                    omega_min,
                    omega_max,
                );
                realisation.fade(self.fade_m);
                realisation.keep(self.components.as_deref());
                let mut target = ComponentPsd::default();
                for c in Component::ALL {
                    let kept = self.keeps(c);
                    *target.of_mut(c) = bins
                        .iter()
                        .map(|&w| if kept { spectrum.psd(c, w) } else { 0.0 })
                        .collect();
                }
                let realised = realisation.realised_psd(&bins)?;
                Ok(Irregularities {
                    realisation,
                    psd: Some(PsdTable {
                        wavenumber_rad_per_m: bins,
                        target: Some(target),
                        realised,
                    }),
                })
            }
            None => {
                let text = file_text.ok_or_else(|| {
                    ParamError::key("file", "the text of the irregularity file was not given")
                })?;
                let mut realisation = Realisation::from_csv(text)?;
                realisation.fade(self.fade_m);
                realisation.keep(self.components.as_deref());
                let psd = realisation.uniform_spacing_m().map(|_| {
                    let bins = realisation.bins_in(omega_min, omega_max);
                    let realised = realisation
                        .realised_psd(&bins)
                        .expect("uniformly spaced points");
                    PsdTable {
                        wavenumber_rad_per_m: bins,
                        target: None,
                        realised,
                    }
                });
                Ok(Irregularities { realisation, psd })
            }
        }
    }

    /// [`Self::realise`] with the file read through the caller's `files`
    /// (relative to the case); a problem in the file names the file.
    pub fn resolve(&self, files: &dyn FileReader) -> Result<Irregularities, SectionError> {
        match &self.file {
            Some(written) if self.spectrum.is_none() => {
                self.check()?;
                let file = files.read("file", written)?;
                self.realise(Some(&file.text))
                    .map_err(|e| SectionError::in_file(file.path, e))
            }
            _ => Ok(self.realise(None)?),
        }
    }
}
