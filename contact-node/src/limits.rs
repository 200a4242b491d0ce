//! Running-safety limits of the wheel–rail forces, which results are read
//! against. The contact evaluator reports the forces (Q, Y and the largest
//! Y/Q of a step); the limits of the codes live here, beside them.
//!
//! - Nadal's flange-climb limit of Y/Q (Nadal 1908),
//!   `(Y/Q)_lim = (tan γ − μ) / (1 + μ tan γ)` for the flange angle γ and the
//!   friction μ of the wheel–rail pair ([`nadal_limit`]); EN 14363 and
//!   UIC 518 take the conventional [`Y_OVER_Q_LIMIT`] = 0.8 instead, below
//!   Nadal's value for the usual flange angles (1.20 for γ = 70°, μ = 0.36).
//! - Prud'homme's track-shift limit of the wheelset's lateral force ΣY
//!   (Prud'homme 1967, as EN 14363 writes it), `(ΣY)_lim = α (10 kN + P₀/3)`
//!   for the static axle load P₀, α = 1 for passenger vehicles and
//!   locomotives, 0.85 for freight wagons ([`prudhomme_limit_n`]).
//! - Wheel unloading ΔQ/Q₀ = (Q₀ − Q)/Q₀: 0.9 under crosswind (EN 14067-6),
//!   0.6 on a twisted track (EN 14363).

/// The Y/Q limit drawn against `max_y_over_q`: 0.8, the conventional
/// quasi-static limit (Y/Q)lim of EN 14363 and UIC 518 against flange
/// climbing (module docs: below Nadal's value for the usual flange angles).
pub const Y_OVER_Q_LIMIT: f64 = 0.8;

/// The wheel-unloading limit ΔQ/Q₀ under crosswind (EN 14067-6).
pub const UNLOADING_LIMIT_CROSSWIND: f64 = 0.9;

/// The wheel-unloading limit ΔQ/Q₀ on a twisted track (EN 14363).
pub const UNLOADING_LIMIT_TWIST: f64 = 0.6;

/// Nadal's limit of Y/Q for flange angle `flange_angle_rad` and friction `mu`.
pub fn nadal_limit(flange_angle_rad: f64, mu: f64) -> f64 {
    let t = flange_angle_rad.tan();
    (t - mu) / (1.0 + mu * t)
}

/// Prud'homme's limit of the wheelset's lateral force ΣY, N, for the static
/// axle load `axle_load_n` (N) and the factor `alpha` (1 for passenger
/// vehicles and locomotives, 0.85 for freight wagons).
pub fn prudhomme_limit_n(axle_load_n: f64, alpha: f64) -> f64 {
    alpha * (10e3 + axle_load_n / 3.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference: Nadal's formula by hand. γ = 60°, μ = 0.3:
    // (1.732051 − 0.3)/(1 + 0.519615) = 0.942377; γ = 70°, μ = 0.5:
    // (2.747477 − 0.5)/(1 + 1.373739) = 0.946809; μ = 0: tan γ.
    #[test]
    fn nadal_by_hand() {
        let deg = std::f64::consts::PI / 180.0;
        assert!((nadal_limit(60.0 * deg, 0.3) - 0.942_377).abs() < 1e-6);
        assert!((nadal_limit(70.0 * deg, 0.5) - 0.946_809).abs() < 1e-6);
        assert!((nadal_limit(70.0 * deg, 0.36) - 1.200_285).abs() < 1e-6);
        assert!((nadal_limit(45.0 * deg, 0.0) - 1.0).abs() < 1e-12);
    }

    // Reference: the Manchester benchmark vehicle (cases/vehicles/manchester.toml:
    // car body 32 t, bogie frames 2 × 2.615 t, wheelsets 4 × 1.813 t, 4 axles):
    // P₀ = 9.81 m/s² · 44.482 t / 4 = 109.09 kN; (ΣY)_lim = 10 + 109.09/3 = 46.36 kN.
    #[test]
    fn prudhomme_for_the_manchester_axle_load() {
        let p0: f64 = 9.81 * (32_000.0 + 2.0 * 2_615.0 + 4.0 * 1_813.0) / 4.0;
        assert!((p0 - 109_092.1).abs() < 1.0, "{p0}");
        let lim = prudhomme_limit_n(p0, 1.0);
        assert!((lim - 46_364.0).abs() < 1.0, "{lim}");
        assert!((prudhomme_limit_n(p0, 0.85) - 0.85 * lim).abs() < 1e-9);
    }
}
