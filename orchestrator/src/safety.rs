//! Running-safety quantities of a vehicle run, as EN 14363 processes them:
//! the building blocks a post-processor applies to `timeseries.csv`. The
//! limits they are read against (Nadal, Prud'homme, wheel unloading) are
//! `railbridge_contact::limits`.
//!
//! - [`sliding_mean`]: the mean over a sliding window of track length
//!   (EN 14363 takes the guiding forces as 2 m sliding means, so that a
//!   short impact does not count as a derailment risk). The window of a
//!   sample covers the `n` samples ending at it, `n = round(2 m / (V Δt))`;
//!   the first `n − 1` samples have no full window and are left out.
//! - [`wheel_unloading`]: `ΔQ/Q₀ = (Q₀ − Q)/Q₀` per sample.
//! - [`peak`]: the largest value of a series, where it occurred.
//! - [`time_in`]: how long a condition holds (flange contact time).

/// The track length of the sliding means of the guiding forces, m.
pub const SLIDING_WINDOW_M: f64 = 2.0;

/// Samples in the sliding window of `window_m` at speed `speed_m_s` and time
/// step `dt_s` (at least one).
pub fn window_samples(window_m: f64, speed_m_s: f64, dt_s: f64) -> usize {
    let n = (window_m / (speed_m_s * dt_s)).round();
    if n.is_finite() && n >= 1.0 {
        n as usize
    } else {
        1
    }
}

/// The mean of every `n` consecutive samples of `x`: element `k` is the mean
/// of `x[k..k + n]`, the window that ends at sample `k + n − 1`. Empty when
/// `x` is shorter than `n`. Summed in a running total corrected by the
/// sample leaving the window; exact to rounding for any length.
pub fn sliding_mean(x: &[f64], n: usize) -> Vec<f64> {
    let n = n.max(1);
    if x.len() < n {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(x.len() + 1 - n);
    // Kahan-compensated running sum: long runs do not drift.
    let (mut sum, mut c) = (0.0_f64, 0.0_f64);
    let add = |sum: &mut f64, c: &mut f64, v: f64| {
        let y = v - *c;
        let t = *sum + y;
        *c = (t - *sum) - y;
        *sum = t;
    };
    for &v in &x[..n] {
        add(&mut sum, &mut c, v);
    }
    out.push(sum / n as f64);
    for k in n..x.len() {
        add(&mut sum, &mut c, x[k]);
        add(&mut sum, &mut c, -x[k - n]);
        out.push(sum / n as f64);
    }
    out
}

/// The wheel unloading ΔQ/Q₀ of every sample of the vertical wheel force
/// `q` (N) against the static wheel load `q0` (N): 0 at the static load, 1
/// for a wheel that lifts, negative for one loaded above it.
pub fn wheel_unloading(q: &[f64], q0: f64) -> Vec<f64> {
    q.iter().map(|&q| (q0 - q) / q0).collect()
}

/// The largest value of a series and its index (`None` for an empty series
/// or one without a finite value).
pub fn peak(x: &[f64]) -> Option<(usize, f64)> {
    x.iter()
        .copied()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .fold(None, |best, (i, v)| match best {
            Some((_, b)) if b >= v => best,
            _ => Some((i, v)),
        })
}

/// How long `condition` holds over samples `x` of time step `dt_s`, s.
pub fn time_in(x: &[f64], dt_s: f64, condition: impl Fn(f64) -> bool) -> f64 {
    x.iter().filter(|&&v| condition(v)).count() as f64 * dt_s
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference: hand-computed means of 1..=6 over windows of 3.
    #[test]
    fn sliding_mean_by_hand() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        assert_eq!(sliding_mean(&x, 3), [2.0, 3.0, 4.0, 5.0]);
        assert_eq!(sliding_mean(&x, 1), x);
        assert_eq!(sliding_mean(&x, 6), [3.5]);
        assert!(sliding_mean(&x, 7).is_empty());
    }

    // Reference: a 2 m window at 100 km/h and Δt = 1 ms is 2 / (27.78 · 0.001)
    // = 72 samples; a 1 ms impact of 72 kN (one sample) then averages to
    // 1 kN over the window.
    #[test]
    fn a_short_impact_is_averaged_over_two_metres() {
        let n = window_samples(SLIDING_WINDOW_M, 100.0 / 3.6, 1e-3);
        assert_eq!(n, 72);
        let mut y = vec![0.0; 500];
        y[250] = 72e3;
        let m = sliding_mean(&y, n);
        let (_, top) = peak(&m).unwrap();
        assert!((top - 1e3).abs() < 1e-9, "{top}");
    }

    // Reference: the running sum stays exact to rounding over a long run
    // (10⁶ samples of a constant, then a step), compared with direct means.
    #[test]
    fn the_running_sum_does_not_drift() {
        let mut x = vec![0.1; 1_000_000];
        x.extend(std::iter::repeat_n(0.7, 1000));
        let m = sliding_mean(&x, 1000);
        assert!((m[0] - 0.1).abs() < 1e-15);
        assert!((m[m.len() - 1] - 0.7).abs() < 1e-12, "{}", m[m.len() - 1]);
    }

    // Reference: ΔQ/Q₀ by hand for Q₀ = 50 kN.
    #[test]
    fn unloading_by_hand() {
        let u = wheel_unloading(&[50e3, 5e3, 0.0, 60e3], 50e3);
        assert_eq!(u, [0.0, 0.9, 1.0, -0.2]);
        assert_eq!(peak(&u), Some((2, 1.0)));
        let limit = railbridge_contact::limits::UNLOADING_LIMIT_CROSSWIND;
        assert!(time_in(&u, 1e-3, |v| v >= limit) > 1.99e-3);
    }

    #[test]
    fn peak_skips_what_is_not_finite() {
        assert_eq!(peak(&[]), None);
        assert_eq!(peak(&[f64::NAN]), None);
        assert_eq!(peak(&[1.0, f64::NAN, 3.0, 2.0]), Some((2, 3.0)));
        // The first of equal maxima.
        assert_eq!(peak(&[3.0, 3.0]), Some((0, 3.0)));
    }
}
