//! Tangential contact: Kalker's FASTSIM with a configurable grid.
//!
//! Section 3.3, stage 3, and Figure 7 of the seed paper. The ellipse
//! x²/a² + y²/b² ≤ 1 (x the rolling direction) is cut into `strips` strips
//! of equal width 2b/`strips` along y; each strip runs from its leading edge
//! x = a(y) = a√(1 − y²/b²), where material enters with zero traction, to its
//! trailing edge −a(y), in `elements` equal steps dx.
//!
//! Kalker's simplified theory relates the surface displacement to the local
//! traction through flexibilities (README of the reference data)
//!
//! L₁ = 8a/(3C₁₁G), L₂ = 8a/(3C₂₂G), L₃ = πa√(a/b)/(4C₂₃G),
//!
//! so that in the stick zone the traction grows along the strip as
//!
//! ∂px/∂x = ξx/L₁ − φ y/L₃,  ∂py/∂x = ξy/L₂ + φ x/L₃,
//!
//! integrated from the leading edge. At each element centre the traction is
//! limited to the traction bound μ p(x, y) (Coulomb): if the stick value
//! exceeds it, the element slides and its traction is the bound times the
//! direction of the stick value. The traction bound is
//!
//! * elliptic (Hertz): p = p₀ √(1 − x²/a² − y²/b²), p₀ = 3N/(2πab), or
//! * parabolic: p = (2N/πab)(1 − x²/a² − y²/b²) (Kalker's FASTSIM variant),
//!
//! in both cases renormalised on the grid so that Σ p dA = N exactly (so full
//! slip gives |T| = μN exactly).
//!
//! The parabolic bound is Kalker's: the "pressure" of the simplified theory's
//! own normal problem (a Winkler foundation under the quadratic undeformed
//! distance), peak 2N/(πab), the same formula CONTACT uses for its B = 3
//! option. Both bounds are checked against the closed-form solution of the
//! continuous strip problem for pure longitudinal creepage (tests/fastsim.rs,
//! within 2e-5 μN on 200 × 200).
//!
//! **The single-patch reference with the parabolic bound.** CONTACT's
//! `examples/fastsim.inp` (a = 8 mm, b = 4 mm, ξy = −0.000625,
//! φ = 0.625 1/m) gives Fy/(μN) = −0.6118 with the parabolic bound; this
//! implementation gives −0.6509 on 40 × 40 and −0.6477 on 400 × 400. The case
//! is ill-conditioned for that bound: the spin's stick traction
//! φ(a_y² − x²)/(2L₃) has the parabolic bound's shape, with amplitude
//! φa²/(2L₃) = 490.3 N/mm² against μ·2N/(πab) = 489.4 N/mm², so stick or slip
//! near the leading edge is decided by O(dx) details of the discretisation.
//! A CONTACT-style rectangular grid (element centres over 1.1 × the
//! ellipse's box, marching with full steps from the exterior element, first
//! order) gives −0.598 at 44 × 44, −0.6375 at 220, −0.6460 at 1760 and
//! extrapolates to −0.6472, the limit of this (second-order) FASTSIM too:
//! CONTACT's figure is a coarse-grid value, not a different model. With the
//! elliptic bound the case is well conditioned (−0.5980 here at 40 × 40,
//! −0.5928 on the 44 × 44 rectangular grid, CONTACT −0.6016).
//!
//! The resultants are the forces T_x = Σ px dA, T_y = Σ py dA and the spin
//! moment M_z = Σ (x py − y px) dA of eqs. (9)–(10), on the wheel (body whose
//! velocity minus the rail's defines the creepages, eq. (8)), in the contact
//! frame (x rolling direction, z the contact normal). For small creepages they
//! reproduce the linear theory Fx = −GabC₁₁ξx, Fy = −Gab(C₂₂ξy + √(ab)C₂₃φ)
//! (midpoint integration, exact in x for linear tractions).

use crate::error::{ContactError, finite, positive};
use crate::hertz::Material;
use crate::kalker::{self, CreepCoefficients};
use crate::tangential::TangentialLaw;

/// Shape of the traction bound μ p(x, y); in case files `"elliptic"` or `"parabolic"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TractionBound {
    /// Hertzian (semi-ellipsoidal) pressure.
    #[default]
    Elliptic,
    /// Parabolic pressure (Kalker's FASTSIM variant).
    Parabolic,
}

/// The FASTSIM discretisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastsimConfig {
    /// Number of strips across the ellipse (lateral direction).
    pub strips: usize,
    /// Number of elements along each strip (rolling direction).
    pub elements: usize,
    /// Traction bound.
    pub bound: TractionBound,
}

impl Default for FastsimConfig {
    fn default() -> Self {
        Self {
            strips: 20,
            elements: 20,
            bound: TractionBound::Elliptic,
        }
    }
}

/// Creepages of one contact (eq. (8)): dimensionless ξx, ξy and spin φ in 1/m.
/// In case files: `{ longitudinal = 0.0, lateral = -0.000625, spin_per_m = 0.625 }`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Creepages {
    /// Longitudinal creepage ξx.
    pub longitudinal: f64,
    /// Lateral creepage ξy.
    pub lateral: f64,
    /// Spin creepage φ, 1/m.
    pub spin_per_m: f64,
}

/// One contact patch: ellipse, load, material, friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchInput {
    /// Semi-axis in the rolling direction, m.
    pub a: f64,
    /// Lateral semi-axis, m.
    pub b: f64,
    /// Normal force, N (≥ 0).
    pub normal_force: f64,
    /// Material of both bodies.
    pub material: Material,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
}

/// The tangential resultants of one patch, in the contact frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TangentialForces {
    /// T_x, N.
    pub fx: f64,
    /// T_y, N.
    pub fy: f64,
    /// M_z, N m.
    pub mz: f64,
    /// Fraction of the contact area that slides (0 = full stick, 1 = full slip).
    pub slip_fraction: f64,
}

impl FastsimConfig {
    /// Checks the grid (1 ≤ strips, elements ≤ 2000).
    pub fn validate(&self) -> Result<(), ContactError> {
        for (name, v) in [
            ("grid.strips", self.strips),
            ("grid.elements", self.elements),
        ] {
            if !(1..=2000).contains(&v) {
                return Err(ContactError::parameter(
                    name,
                    v as f64,
                    "expected an integer from 1 to 2000",
                ));
            }
        }
        Ok(())
    }
}

impl PatchInput {
    /// Checks the patch parameters.
    pub fn validate(&self) -> Result<(), ContactError> {
        positive("semi_axis_a", self.a)?;
        positive("semi_axis_b", self.b)?;
        finite("normal_force_n", self.normal_force)?;
        if self.normal_force < 0.0 {
            return Err(ContactError::parameter(
                "normal_force_n",
                self.normal_force,
                "expected a normal force >= 0",
            ));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(ContactError::parameter(
                "friction",
                self.friction,
                "expected a friction coefficient >= 0",
            ));
        }
        Ok(())
    }
}

/// FASTSIM for one patch, with the coefficients looked up from Kalker's table
/// (errors if a/b is outside the table). See the module docs.
pub fn fastsim(
    patch: &PatchInput,
    creep: &Creepages,
    config: &FastsimConfig,
) -> Result<TangentialForces, ContactError> {
    patch.validate()?;
    config.validate()?;
    finite("creepage.longitudinal", creep.longitudinal)?;
    finite("creepage.lateral", creep.lateral)?;
    finite("creepage.spin_per_m", creep.spin_per_m)?;
    let c = kalker::coefficients(patch.a, patch.b, patch.material.poisson_ratio)?;
    Ok(fastsim_with(patch, creep, config, &c))
}

/// FASTSIM with given coefficients (no checks; the inputs must be valid). This is
/// the inner loop used by the wheel evaluation.
pub fn fastsim_with(
    patch: &PatchInput,
    creep: &Creepages,
    config: &FastsimConfig,
    c: &CreepCoefficients,
) -> TangentialForces {
    fastsim_normalised(patch, creep, config, c, None)
}

/// The dimensionless discrete integral S of the pressure shape over the grid of
/// the unit ellipse (Σ shape dA / (a b)), which depends on the grid only; pass
/// it to [`fastsim_normalised`] to avoid recomputing it.
pub fn grid_pressure_sum(config: &FastsimConfig) -> f64 {
    let (ny, nx) = (config.strips, config.elements);
    let dy = 2.0 / ny as f64;
    let mut s = 0.0;
    for j in 0..ny {
        let y = -1.0 + (j as f64 + 0.5) * dy;
        let ay = (1.0 - y * y).max(0.0).sqrt();
        let dx = 2.0 * ay / nx as f64;
        for i in 0..nx {
            let x = ay - (i as f64 + 0.5) * dx;
            let q = (1.0 - x * x - y * y).max(0.0);
            s += match config.bound {
                TractionBound::Elliptic => q.sqrt(),
                TractionBound::Parabolic => q,
            } * dx
                * dy;
        }
    }
    s
}

/// [`fastsim_with`] with the grid's pressure sum `norm` = [`grid_pressure_sum`]
/// precomputed (or `None` to compute it).
pub fn fastsim_normalised(
    patch: &PatchInput,
    creep: &Creepages,
    config: &FastsimConfig,
    c: &CreepCoefficients,
    norm: Option<f64>,
) -> TangentialForces {
    let (a, b) = (patch.a, patch.b);
    let n = patch.normal_force;
    if n <= 0.0 || a <= 0.0 || b <= 0.0 {
        return TangentialForces::default();
    }
    let g = patch.material.shear_modulus_pa;
    let l1 = 8.0 * a / (3.0 * c.c11 * g);
    let l2 = 8.0 * a / (3.0 * c.c22 * g);
    let l3 = std::f64::consts::PI * a * (a / b).sqrt() / (4.0 * c.c23 * g);
    let (kx, ky, kphi) = (
        creep.longitudinal / l1,
        creep.lateral / l2,
        creep.spin_per_m / l3,
    );
    let ny = config.strips;
    let nx = config.elements;
    let dy = 2.0 * b / ny as f64;
    // Discrete integral of the pressure shape (renormalisation): a b S(grid).
    let psum = a * b * norm.unwrap_or_else(|| grid_pressure_sum(config));
    if psum <= 0.0 {
        return TangentialForces::default();
    }
    let p_scale = patch.friction * n / psum;

    let (mut fx, mut fy, mut mz, mut slip_area, mut area) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let strip = Strip {
        a,
        b,
        dy,
        nx,
        kx,
        ky,
        kphi,
        inv_a2: 1.0 / (a * a),
        p2: p_scale * p_scale,
        elliptic: config.bound == TractionBound::Elliptic,
    };
    // The strips are independent: LANES at a time, each lane the scalar
    // sweep of one strip in the same order of operations (the same bits as
    // one strip after the other), summed in the order of the strips.
    let mut j = 0;
    while j < ny {
        let lanes = (ny - j).min(LANES);
        let sums = strip.sweep(j, lanes);
        for s in &sums[..lanes] {
            fx += s.fx * s.da;
            fy += s.fy * s.da;
            mz += s.mz * s.da;
            slip_area += s.slipping as f64 * s.da;
            area += nx as f64 * s.da;
        }
        j += lanes;
    }
    TangentialForces {
        fx,
        fy,
        mz,
        slip_fraction: if area > 0.0 { slip_area / area } else { 0.0 },
    }
}

/// Strips swept together by [`Strip::sweep`].
const LANES: usize = 4;

/// What the sweep of the strips needs of a patch (see [`fastsim_normalised`]).
struct Strip {
    a: f64,
    b: f64,
    dy: f64,
    nx: usize,
    kx: f64,
    ky: f64,
    kphi: f64,
    inv_a2: f64,
    p2: f64,
    elliptic: bool,
}

/// One strip's sums: Σ p_x, Σ p_y, Σ (x p_y − y p_x), the slipping
/// elements and the element area.
#[derive(Clone, Copy, Default)]
struct StripSums {
    fx: f64,
    fy: f64,
    mz: f64,
    slipping: usize,
    da: f64,
}

impl Strip {
    /// Sweeps strips `first` … `first + lanes − 1` (lanes ≤ [`LANES`]) from
    /// the leading edge: the stick increment over each element (exact for
    /// the x-linear spin term), then the Coulomb bound (compared squared,
    /// bound² = (μ p)²). Unused lanes sweep a copy of the first strip.
    fn sweep(&self, first: usize, lanes: usize) -> [StripSums; LANES] {
        let (a, b, nx) = (self.a, self.b, self.nx);
        let mut y = [0.0; LANES];
        let mut yb2 = [0.0; LANES];
        let mut ay = [0.0; LANES];
        let mut dx = [0.0; LANES];
        let mut kxy = [0.0; LANES];
        for l in 0..LANES {
            let j = first + if l < lanes { l } else { 0 };
            y[l] = -b + (j as f64 + 0.5) * self.dy;
            yb2[l] = (y[l] / b) * (y[l] / b);
            ay[l] = a * (1.0 - yb2[l]).max(0.0).sqrt();
            dx[l] = 2.0 * ay[l] / nx as f64;
            kxy[l] = (self.kx - self.kphi * y[l]) * dx[l];
        }
        let (mut px, mut py) = ([0.0f64; LANES], [0.0f64; LANES]);
        let mut x_prev = ay; // the leading edge, where the traction is zero
        let (mut sfx, mut sfy, mut smz) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        let mut nslip = [0usize; LANES];
        for i in 0..nx {
            for l in 0..LANES {
                let x = ay[l] - (i as f64 + 0.5) * dx[l];
                let step = x_prev[l] - x;
                px[l] -= if i == 0 { kxy[l] * 0.5 } else { kxy[l] };
                py[l] -= self.ky * step + self.kphi * 0.5 * (x_prev[l] * x_prev[l] - x * x);
                x_prev[l] = x;
                let q = (1.0 - x * x * self.inv_a2 - yb2[l]).max(0.0);
                let bound2 = if self.elliptic {
                    self.p2 * q
                } else {
                    self.p2 * q * q
                };
                let mag2 = px[l] * px[l] + py[l] * py[l];
                // Slipping implies mag2 > bound2 ≥ 0; a stuck element is
                // scaled by exactly 1.
                let slipping = mag2 > bound2;
                let sc = if slipping {
                    (bound2 / mag2).sqrt()
                } else {
                    1.0
                };
                px[l] *= sc;
                py[l] *= sc;
                nslip[l] += slipping as usize;
                sfx[l] += px[l];
                sfy[l] += py[l];
                smz[l] += x * py[l] - y[l] * px[l];
            }
        }
        let mut out = [StripSums::default(); LANES];
        for l in 0..LANES {
            out[l] = StripSums {
                fx: sfx[l],
                fy: sfy[l],
                mz: smz[l],
                slipping: nslip[l],
                da: dx[l] * self.dy,
            };
        }
        out
    }
}

/// FASTSIM as a [`TangentialLaw`]: the grid and bound of a [`FastsimConfig`],
/// with the grid's pressure sum ([`grid_pressure_sum`]) computed once, and
/// Kalker's coefficients looked up for each patch (clamped to the table's
/// range of a/b, see [`kalker::coefficients_clamped`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fastsim {
    config: FastsimConfig,
    norm: f64,
}

impl Fastsim {
    /// FASTSIM with the grid and bound of `config` (which must be valid:
    /// [`FastsimConfig::validate`]).
    pub fn new(config: FastsimConfig) -> Self {
        Self {
            norm: grid_pressure_sum(&config),
            config,
        }
    }

    /// The grid and bound.
    pub fn config(&self) -> &FastsimConfig {
        &self.config
    }
}

impl TangentialLaw for Fastsim {
    fn forces(&self, patch: &PatchInput, creepages: &Creepages) -> TangentialForces {
        let coef = kalker::coefficients_clamped(patch.a, patch.b, patch.material.poisson_ratio);
        fastsim_normalised(patch, creepages, &self.config, &coef, Some(self.norm))
    }
}

/// Kalker's linear theory for the same patch (see [`crate::kalker`]).
pub fn linear_theory(
    patch: &PatchInput,
    creep: &Creepages,
    c: &CreepCoefficients,
) -> TangentialForces {
    let g = patch.material.shear_modulus_pa;
    let ab = patch.a * patch.b;
    let sab = ab.sqrt();
    TangentialForces {
        fx: -g * ab * c.c11 * creep.longitudinal,
        fy: -g * ab * (c.c22 * creep.lateral + sab * c.c23 * creep.spin_per_m),
        mz: -g * ab * sab * (-c.c23 * creep.lateral + sab * c.c33 * creep.spin_per_m),
        slip_fraction: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sweep one strip after the other, as FASTSIM is usually written
    /// (Kalker 1982): the reference the lanes must reproduce bit for bit.
    fn one_strip_at_a_time(
        patch: &PatchInput,
        creep: &Creepages,
        config: &FastsimConfig,
        c: &CreepCoefficients,
    ) -> TangentialForces {
        let (a, b) = (patch.a, patch.b);
        let g = patch.material.shear_modulus_pa;
        let l1 = 8.0 * a / (3.0 * c.c11 * g);
        let l2 = 8.0 * a / (3.0 * c.c22 * g);
        let l3 = std::f64::consts::PI * a * (a / b).sqrt() / (4.0 * c.c23 * g);
        let (kx, ky, kphi) = (
            creep.longitudinal / l1,
            creep.lateral / l2,
            creep.spin_per_m / l3,
        );
        let (ny, nx) = (config.strips, config.elements);
        let dy = 2.0 * b / ny as f64;
        let psum = a * b * grid_pressure_sum(config);
        let p_scale = patch.friction * patch.normal_force / psum;
        let (mut fx, mut fy, mut mz, mut slip_area, mut area) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let inv_a2 = 1.0 / (a * a);
        let p2 = p_scale * p_scale;
        for j in 0..ny {
            let y = -b + (j as f64 + 0.5) * dy;
            let yb2 = (y / b) * (y / b);
            let ay = a * (1.0 - yb2).max(0.0).sqrt();
            let dx = 2.0 * ay / nx as f64;
            let da = dx * dy;
            let kxy = (kx - kphi * y) * dx;
            let (mut px, mut py) = (0.0f64, 0.0f64);
            let mut x_prev = ay;
            let (mut sfx, mut sfy, mut smz, mut nslip) = (0.0, 0.0, 0.0, 0usize);
            for i in 0..nx {
                let x = ay - (i as f64 + 0.5) * dx;
                let step = x_prev - x;
                px -= if i == 0 { kxy * 0.5 } else { kxy };
                py -= ky * step + kphi * 0.5 * (x_prev * x_prev - x * x);
                x_prev = x;
                let q = (1.0 - x * x * inv_a2 - yb2).max(0.0);
                let bound2 = match config.bound {
                    TractionBound::Elliptic => p2 * q,
                    TractionBound::Parabolic => p2 * q * q,
                };
                let mag2 = px * px + py * py;
                if mag2 > bound2 {
                    let sc = if mag2 > 0.0 {
                        (bound2 / mag2).sqrt()
                    } else {
                        0.0
                    };
                    px *= sc;
                    py *= sc;
                    nslip += 1;
                }
                sfx += px;
                sfy += py;
                smz += x * py - y * px;
            }
            fx += sfx * da;
            fy += sfy * da;
            mz += smz * da;
            slip_area += nslip as f64 * da;
            area += nx as f64 * da;
        }
        TangentialForces {
            fx,
            fy,
            mz,
            slip_fraction: slip_area / area,
        }
    }

    /// Reference: the strip-by-strip sweep. The lanes give the same bits for
    /// every grid (strips that are and are not a multiple of the lanes, 1
    /// to 23), both bounds, and creepages from full stick to full slip, with
    /// spin of both signs.
    #[test]
    fn the_lanes_give_the_strip_by_strip_sweep_bit_for_bit() {
        let material = Material {
            shear_modulus_pa: 82e9,
            poisson_ratio: 0.28,
        };
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move |lo: f64, hi: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..400 {
            let patch = PatchInput {
                a: uniform(2e-3, 9e-3),
                b: uniform(2e-3, 9e-3),
                normal_force: uniform(1e3, 1.2e5),
                material,
                friction: uniform(0.1, 0.5),
            };
            let scale = 10f64.powf(uniform(-6.0, -1.0));
            let creep = Creepages {
                longitudinal: scale * uniform(-1.0, 1.0),
                lateral: scale * uniform(-1.0, 1.0),
                spin_per_m: 100.0 * scale * uniform(-1.0, 1.0),
            };
            let config = FastsimConfig {
                strips: 1 + case % 23,
                elements: 1 + (case * 7) % 29,
                bound: if case % 2 == 0 {
                    TractionBound::Elliptic
                } else {
                    TractionBound::Parabolic
                },
            };
            let c = kalker::coefficients_clamped(patch.a, patch.b, material.poisson_ratio);
            let want = one_strip_at_a_time(&patch, &creep, &config, &c);
            let got = fastsim_normalised(&patch, &creep, &config, &c, None);
            for (g, w) in [
                (got.fx, want.fx),
                (got.fy, want.fy),
                (got.mz, want.mz),
                (got.slip_fraction, want.slip_fraction),
            ] {
                assert_eq!(
                    g.to_bits(),
                    w.to_bits(),
                    "case {case}: {got:?} against {want:?}"
                );
            }
        }
    }
}
