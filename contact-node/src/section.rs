//! `[contact]` of a coupled case, as a user writes it: [`ContactSection`].
//!
//! The section holds every key of the node's parameters
//! ([`ContactNodeConfig`]) except `wheelsets`, which the orchestrator counts
//! from the vehicle files, and names the profiles by path instead of
//! carrying their text:
//!
//! ```toml
//! [contact]
//! jacobian = false                   # optional, as the node's keys
//! contact_damping_n_s_per_m = 0.0    # optional
//! traction_bound = "elliptic"        # optional
//! grid = { strips = 20, elements = 20 }  # optional
//! tangential_law = "fastsim"         # optional: or "polach", "exact"
//! contact_points = "single"          # optional: "single" or "two_point" (crate::wheel, "Two-point contact")
//!
//! [contact.profiles]
//! wheel = "profiles/MBench_S1002_v3.prw"  # paths as the reader resolves them (.prw/.prr: SIMPACK, .csv: y_mm,z_mm)
//! rail = "profiles/MBench_UIC60_v3.prr"
//! rail_cant_rad = 0.0
//! gauge_mm = 1435.0
//! flange_back_mm = 1360.0
//! wheel_radius_mm = 460.0
//!
//! [contact.table]                    # optional
//! lateral_shift_mm = { from = -12.0, to = 12.0, step = 0.1 }
//!
//! [contact.material]
//! shear_modulus_pa = 82.0e9
//! poisson_ratio = 0.28
//! friction = 0.3
//! ```
//!
//! The node's `irregularities` are not a key of the section: the
//! orchestrator puts the samples it generates into the node's parameters
//! ([`ContactNodeConfig::irregularities`]); `resolve` leaves them `None`.
//!
//! [`ContactSection::resolve`] reads both profiles through the caller's
//! [`FileReader`], checks that each reads as a profile of its kind (an error
//! names the file, the line and the point), and returns the node's
//! parameters with the profiles' text, their file names and the format their
//! extensions imply ([`ProfileText::new`]). Errors name keys relative to the
//! section (`profiles.wheel`, `wheelsets`).

use crate::config::{GridConfig, MaterialConfig, ProfileText, ProfilesConfig, TableSettings};
use crate::fastsim::TractionBound;
use crate::node::ContactNodeConfig;
use crate::profile::ProfileKind;
use crate::tangential::TangentialLawName;
use crate::wheel::ContactPoints;
use railbridge_schemas::files::{FileReader, SectionError};
use railbridge_schemas::params::ParamError;
use serde::Deserialize;
use serde::de::IgnoredAny;

/// `[contact]` of a coupled case (module docs).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSection {
    /// Refused by [`ContactSection::resolve`]: the wheelsets are counted from
    /// the vehicle files.
    #[serde(default)]
    wheelsets: Option<IgnoredAny>,
    /// Also write `wheel_load_jacobian` (default false).
    #[serde(default)]
    pub jacobian: bool,
    /// Contact damping c of N = C δ^{3/2} + c δ̇, N s/m (default 0).
    #[serde(default)]
    pub contact_damping_n_s_per_m: f64,
    /// FASTSIM traction bound (default elliptic).
    #[serde(default)]
    pub traction_bound: TractionBound,
    /// FASTSIM grid (default 20 × 20).
    #[serde(default)]
    pub grid: GridConfig,
    /// The tangential law (default FASTSIM, [`crate::tangential`]).
    #[serde(default)]
    pub tangential_law: TangentialLawName,
    /// The profile files and their placement on the track.
    pub profiles: ProfilesConfig<String>,
    /// The geometry lookup table (defaults: −12 to 12 mm by 0.1 mm, free roll).
    #[serde(default)]
    pub table: TableSettings,
    /// Material and friction.
    pub material: MaterialConfig,
    /// Contact points per wheel: `"single"` (default) or `"two_point"`.
    #[serde(default)]
    pub contact_points: ContactPoints,
}

impl ContactSection {
    /// The node's parameters for `wheelsets` wheelsets, with the profiles
    /// read through `files` (module docs).
    pub fn resolve(
        &self,
        files: &dyn FileReader,
        wheelsets: usize,
    ) -> Result<ContactNodeConfig, SectionError> {
        if self.wheelsets.is_some() {
            return Err(SectionError::key(
                "wheelsets",
                "is counted from the vehicle files; remove it",
            ));
        }
        let profiles = self
            .profiles
            .clone()
            .try_map(|kind, written| read_profile(files, kind, &written))?;
        Ok(ContactNodeConfig {
            wheelsets,
            jacobian: self.jacobian,
            load_jacobian: false,
            load_jacobian_every_steps: 1,
            contact_damping_n_s_per_m: self.contact_damping_n_s_per_m,
            traction_bound: self.traction_bound,
            grid: self.grid,
            tangential_law: self.tangential_law,
            profiles,
            table: self.table,
            material: self.material,
            contact_points: self.contact_points,
            irregularities: None,
        })
    }
}

/// Reads the profile of `kind` named `written` (key `profiles.<kind>`) and
/// checks that it reads as a profile of that kind.
fn read_profile(
    files: &dyn FileReader,
    kind: ProfileKind,
    written: &str,
) -> Result<ProfileText, SectionError> {
    let file = files.read(&format!("profiles.{kind}"), written)?;
    let profile = ProfileText::new(file.file_name(), file.text.as_str());
    profile.parse_unnamed(kind).map_err(|e| {
        SectionError::in_file(file.path.as_str(), ParamError::message(e.to_string()))
    })?;
    Ok(profile)
}
