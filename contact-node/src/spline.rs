//! Natural cubic interpolating spline z(y) on strictly increasing abscissae.
//!
//! The profile curves are interpolated by a C² cubic spline so that the slope
//! (contact angle) and the curvature (Hertz, section 3.3) are continuous along
//! the profile. End conditions are natural (z'' = 0 at both ends). Evaluation
//! outside the data range extrapolates linearly with the end slope, but the
//! contact search never leaves the data range.

/// A natural cubic spline through points (yᵢ, zᵢ), yᵢ strictly increasing.
#[derive(Debug, Clone)]
pub struct CubicSpline {
    y: Vec<f64>,
    z: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
    /// Interval look-up: `buckets[b]` is the interval of the left end of
    /// bucket b of equal width over [y₀, y_{n−1}] (see [`CubicSpline::interval`]).
    buckets: Vec<u32>,
    /// Buckets per unit of y.
    bucket_scale: f64,
}

impl CubicSpline {
    /// Builds the spline. The caller guarantees `y` strictly increasing, finite
    /// values and at least 2 points (checked by the profile reader).
    pub fn new(y: Vec<f64>, z: Vec<f64>) -> Self {
        let n = y.len();
        debug_assert!(n >= 2 && z.len() == n);
        let mut m = vec![0.0; n];
        if n > 2 {
            // Tridiagonal system for interior second derivatives (Thomas algorithm).
            let mut c_prime = vec![0.0; n];
            let mut d_prime = vec![0.0; n];
            for i in 1..n - 1 {
                let h0 = y[i] - y[i - 1];
                let h1 = y[i + 1] - y[i];
                let a = h0 / 6.0;
                let b = (h0 + h1) / 3.0;
                let c = h1 / 6.0;
                let d = (z[i + 1] - z[i]) / h1 - (z[i] - z[i - 1]) / h0;
                let denom = b - a * c_prime[i - 1];
                c_prime[i] = c / denom;
                d_prime[i] = (d - a * d_prime[i - 1]) / denom;
            }
            for i in (1..n - 1).rev() {
                m[i] = d_prime[i] - c_prime[i] * m[i + 1];
            }
        }
        Self::with_buckets(y, z, m)
    }

    /// The piecewise-linear interpolant through the same points (all second
    /// derivatives zero): used for profiles with true kinks (knife-edge rails).
    pub fn linear(y: Vec<f64>, z: Vec<f64>) -> Self {
        let n = y.len();
        Self::with_buckets(y, z, vec![0.0; n])
    }

    /// Smallest abscissa.
    pub fn y_min(&self) -> f64 {
        self.y[0]
    }

    /// Largest abscissa.
    pub fn y_max(&self) -> f64 {
        self.y[self.y.len() - 1]
    }

    /// The knots' abscissae.
    pub fn knots(&self) -> &[f64] {
        &self.y
    }

    /// The knots' ordinates.
    pub fn values(&self) -> &[f64] {
        &self.z
    }

    /// The spline with its bucket index (one bucket per knot).
    fn with_buckets(y: Vec<f64>, z: Vec<f64>, m: Vec<f64>) -> Self {
        let n = y.len();
        let span = y[n - 1] - y[0];
        let count = n.max(1);
        let bucket_scale = if span > 0.0 { count as f64 / span } else { 0.0 };
        let mut buckets = Vec::with_capacity(count);
        let mut i = 0usize;
        for b in 0..count {
            let left = y[0] + b as f64 / bucket_scale.max(f64::MIN_POSITIVE);
            while i + 2 < n && y[i + 1] <= left {
                i += 1;
            }
            buckets.push(i as u32);
        }
        Self {
            y,
            z,
            m,
            buckets,
            bucket_scale,
        }
    }

    /// The interval i of `y`: the largest i ≤ n − 2 with y_i ≤ y (0 below
    /// y₀) — what a binary search over the knots gives, found from the
    /// bucket of `y` and a short walk (the profiles' knots are nearly
    /// evenly spaced: a step or two).
    fn interval(&self, y: f64) -> usize {
        let n = self.y.len();
        let b = ((y - self.y[0]) * self.bucket_scale).max(0.0);
        let b = if b.is_finite() {
            (b as usize).min(self.buckets.len() - 1)
        } else {
            0
        };
        let mut i = self.buckets[b] as usize;
        while i + 2 < n && self.y[i + 1] <= y {
            i += 1;
        }
        while i > 0 && self.y[i] > y {
            i -= 1;
        }
        i
    }

    /// Value, first and second derivative at `y`.
    pub fn eval3(&self, y: f64) -> (f64, f64, f64) {
        let n = self.y.len();
        if y < self.y[0] || y > self.y[n - 1] {
            let y0 = if y < self.y[0] {
                self.y[0]
            } else {
                self.y[n - 1]
            };
            let (z0, s0, _) = self.eval3(y0);
            return (z0 + s0 * (y - y0), s0, 0.0);
        }
        let i = self.interval(y);
        let h = self.y[i + 1] - self.y[i];
        let a = (self.y[i + 1] - y) / h;
        let b = (y - self.y[i]) / h;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let z = a * self.z[i]
            + b * self.z[i + 1]
            + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let dz = (self.z[i + 1] - self.z[i]) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0
            + (3.0 * b * b - 1.0) / 6.0 * h * m1;
        let d2z = a * m0 + b * m1;
        (z, dz, d2z)
    }

    /// Value at `y`.
    pub fn eval(&self, y: f64) -> f64 {
        self.eval3(y).0
    }
}

#[cfg(test)]
mod tests {
    /// The interval of a binary search over the knots (the reference of
    /// [`super::CubicSpline::interval`]).
    fn binary_interval(y: &[f64], x: f64) -> usize {
        let n = y.len();
        match y.binary_search_by(|p| p.partial_cmp(&x).unwrap_or(std::cmp::Ordering::Less)) {
            Ok(i) => i.min(n - 2),
            Err(i) => i.saturating_sub(1).min(n - 2),
        }
    }

    /// Reference: a binary search over the knots, on uneven knots (a
    /// geometric run and a cluster), at the knots themselves, between them
    /// and outside the range: the same interval everywhere.
    #[test]
    fn the_bucket_look_up_is_the_binary_search() {
        let mut y: Vec<f64> = (0..40).map(|i| 1.1f64.powi(i) - 1.0).collect();
        let last = y[39];
        y.extend((1..30).map(|i| last + 1e-3 * i as f64));
        let z: Vec<f64> = y.iter().map(|v| v.sin()).collect();
        let s = super::CubicSpline::new(y.clone(), z);
        let mut probes: Vec<f64> = y.clone();
        for w in y.windows(2) {
            probes.extend([0.5 * (w[0] + w[1]), w[1] - 1e-12, w[0] + 1e-12]);
        }
        probes.extend([-1.0, y[0] - 1e-15, y[y.len() - 1], y[y.len() - 1] + 1.0]);
        for p in probes {
            assert_eq!(s.interval(p), binary_interval(&y, p), "at {p}");
        }
    }

    use super::*;

    // Reference: a cubic spline reproduces straight lines exactly, and converges
    // to a smooth function at O(h⁴) in value; tolerances from that order.
    #[test]
    fn reproduces_lines_and_parabola_interior() {
        let y: Vec<f64> = (0..11).map(|i| i as f64 * 0.1).collect();
        let s = CubicSpline::new(y.clone(), y.iter().map(|v| 2.0 * v + 1.0).collect());
        let (z, dz, d2z) = s.eval3(0.537);
        assert!((z - 2.074).abs() < 1e-12 && (dz - 2.0).abs() < 1e-12 && d2z.abs() < 1e-12);
        let yf: Vec<f64> = (0..201).map(|i| i as f64 * 0.005).collect();
        let s = CubicSpline::new(yf.clone(), yf.iter().map(|v| v * v).collect());
        let (z, dz, d2z) = s.eval3(0.5123);
        assert!((z - 0.5123f64.powi(2)).abs() < 1e-9);
        assert!((dz - 2.0 * 0.5123).abs() < 1e-6);
        assert!((d2z - 2.0).abs() < 1e-3);
    }
}
