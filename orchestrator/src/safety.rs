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
//!
//! [`assess`] applies them to a vehicle–bridge run: Y/Q per wheel as the 2 m
//! sliding mean of |Y|/Q (a lifted wheel counts 0) against Nadal's limit of
//! the case's flange angle and friction and against 0.8; |ΣY| per wheelset,
//! 2 m sliding mean, against Prud'homme with α = 1; ΔQ/Q₀ per wheel sample by
//! sample against 0.9; the flange-contact time of each wheel (its wheelset
//! beyond the wheel's onset shift); the largest wheelset displacement and
//! car-body accelerations, unfiltered (EN 14363's filters are not applied).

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

/// The key of [`SafetyInputs`] in `summary.json` (a fact of vehicle–bridge runs).
pub const SAFETY_INPUTS: &str = "running_safety_inputs";

/// What the assessment of a run needs beyond its `timeseries.csv`: the
/// vehicle's motion, its static loads and the wheel–rail pair's limits.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SafetyInputs {
    /// Forward speed V, m/s.
    pub speed_m_s: f64,
    /// World x of the vehicle's origin at t = 0, m (x of a sample: start + V t).
    pub start_x_m: f64,
    /// Mean static wheel load Q₀, N.
    pub static_wheel_load_n: f64,
    /// Static axle load P₀ = 2 Q₀, N.
    pub axle_load_n: f64,
    /// Friction coefficient μ of the contact.
    pub friction: f64,
    /// Flange angle γ of the profile pair (its steepest contact angle), rad.
    pub flange_angle_rad: f64,
    /// Lateral shift of the wheelset at which the left wheel reaches flange contact, m.
    pub left_onset_m: Option<f64>,
    /// Lateral shift (negative) at which the right wheel does, m.
    pub right_onset_m: Option<f64>,
}

/// The largest value of one running-safety quantity over a run, where it
/// occurred, and its limit.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Extreme {
    /// The largest value (for forces, of the magnitude).
    pub max: f64,
    /// When (the end of its sliding window, for sliding means), s.
    pub time_s: f64,
    /// Where: the world x of the vehicle's origin then, m.
    pub x_m: f64,
    /// Which wheelset (1-based), where the quantity is one of a wheelset's.
    pub wheelset: Option<usize>,
    /// Which wheel, where the quantity is one of a wheel's.
    pub side: Option<&'static str>,
    /// The limit it is read against (`None`: no limit applies).
    pub limit: Option<f64>,
    /// `max ≤ limit` (`None` without a limit).
    pub passed: Option<bool>,
}

/// The running-safety assessment of a run (`summary.json`'s `running_safety`
/// and `railbridge safety DIR`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunningSafety {
    /// Y/Q per wheel, 2 m sliding mean of |Y|/Q, against Nadal's limit.
    pub y_over_q_2m: Extreme,
    /// The same quantity against the conventional 0.8 of EN 14363.
    pub y_over_q_2m_convention: Extreme,
    /// |ΣY| per wheelset (Y_left + Y_right), 2 m sliding mean, N, against Prud'homme.
    pub sum_y_2m_n: Extreme,
    /// Wheel unloading ΔQ/Q₀ per wheel (samples), against 0.9 (crosswind).
    pub wheel_unloading: Extreme,
    /// Flange contact time per wheel, s (the wheelset beyond the wheel's onset).
    pub flange_contact_s: Extreme,
    /// The largest |lateral displacement| of a wheelset, m.
    pub wheelset_lateral_m: Extreme,
    /// The largest |lateral car-body acceleration|, m/s² (unfiltered).
    pub carbody_ay_m_s2: Extreme,
    /// The largest |vertical car-body acceleration|, m/s² (unfiltered).
    pub carbody_az_m_s2: Extreme,
    /// Every quantity with a limit passed.
    pub passed: bool,
    /// The 2 m window, samples.
    pub window_samples: usize,
    /// What the assessment was made with.
    pub inputs: SafetyInputs,
}

/// A `timeseries.csv` read into columns.
struct Columns {
    names: Vec<String>,
    data: Vec<Vec<f64>>,
}

impl Columns {
    fn read(text: &str) -> Result<Self, String> {
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let names: Vec<String> = reader
            .headers()
            .map_err(|e| format!("the header: {e}"))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut data = vec![Vec::new(); names.len()];
        for (line, record) in reader.records().enumerate() {
            let record = record.map_err(|e| format!("row {}: {e}", line + 1))?;
            for (c, field) in record.iter().enumerate().take(names.len()) {
                let v = if field.is_empty() {
                    f64::NAN
                } else {
                    field.parse().map_err(|_| {
                        format!(
                            "row {}, column `{}`: `{field}` is not a number",
                            line + 1,
                            names[c]
                        )
                    })?
                };
                data[c].push(v);
            }
        }
        Ok(Self { names, data })
    }

    fn get(&self, name: &str) -> Result<&[f64], String> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.data[i].as_slice())
            .ok_or_else(|| format!("no column `{name}`"))
    }
}

/// The best candidate of several series: the largest value, and where.
#[derive(Default)]
struct Best {
    found: Option<(f64, usize, Option<usize>, Option<&'static str>)>,
}

impl Best {
    fn offer(
        &mut self,
        series: &[f64],
        offset: usize,
        wheelset: Option<usize>,
        side: Option<&'static str>,
    ) {
        if let Some((i, v)) = peak(series)
            && self.found.is_none_or(|(b, ..)| v > b)
        {
            self.found = Some((v, i + offset, wheelset, side));
        }
    }
}

/// [`assess`] of the `timeseries.csv` at `path`.
pub fn assess_file(path: &std::path::Path, inputs: &SafetyInputs) -> Result<RunningSafety, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    assess(&text, inputs)
}

/// Assesses the run whose `timeseries.csv` is `text` (module docs): the
/// sliding means over [`SLIDING_WINDOW_M`], the limits of
/// `railbridge_contact::limits` for `inputs`.
pub fn assess(text: &str, inputs: &SafetyInputs) -> Result<RunningSafety, String> {
    use railbridge_contact::limits;
    let cols = Columns::read(text)?;
    let t = cols.get("t")?;
    if t.len() < 2 {
        return Err("fewer than two rows: nothing to assess".into());
    }
    let dt = t[1] - t[0];
    let n = window_samples(SLIDING_WINDOW_M, inputs.speed_m_s, dt);
    let wheelsets = (1..)
        .take_while(|i| cols.get(&format!("ws{i}_y_m")).is_ok())
        .count();
    if wheelsets == 0 {
        return Err("no wheelset columns (`ws1_y_m`, …): not a vehicle–bridge run".into());
    }
    let (mut yq, mut sum_y, mut unload, mut flange, mut lateral) = (
        Best::default(),
        Best::default(),
        Best::default(),
        Best::default(),
        Best::default(),
    );
    for w in 1..=wheelsets {
        let y_ws = cols.get(&format!("ws{w}_y_m"))?;
        let abs: Vec<f64> = y_ws.iter().map(|v| v.abs()).collect();
        lateral.offer(&abs, 0, Some(w), None);
        let mut forces = Vec::new();
        for side in ["left", "right"] {
            let q = cols.get(&format!("ws{w}_{side}_q_n"))?;
            let y = cols.get(&format!("ws{w}_{side}_y_n"))?;
            // A lifted wheel (Q = 0) has no Y/Q; its unloading says it lifted.
            let ratio: Vec<f64> = q
                .iter()
                .zip(y)
                .map(|(&q, &y)| if q > 0.0 { y.abs() / q } else { 0.0 })
                .collect();
            yq.offer(&sliding_mean(&ratio, n), n - 1, Some(w), Some(side));
            unload.offer(
                &wheel_unloading(q, inputs.static_wheel_load_n),
                0,
                Some(w),
                Some(side),
            );
            let onset = if side == "left" {
                inputs.left_onset_m
            } else {
                inputs.right_onset_m
            };
            if let Some(onset) = onset {
                let secs = time_in(
                    y_ws,
                    dt,
                    |v| if onset > 0.0 { v >= onset } else { v <= onset },
                );
                flange.offer(&[secs], 0, Some(w), Some(side));
            }
            forces.push(y);
        }
        let sum: Vec<f64> = forces[0]
            .iter()
            .zip(forces[1])
            .map(|(a, b)| a + b)
            .collect();
        let mean: Vec<f64> = sliding_mean(&sum, n).iter().map(|v| v.abs()).collect();
        sum_y.offer(&mean, n - 1, Some(w), None);
    }
    let (mut ay, mut az) = (Best::default(), Best::default());
    for (best, name) in [(&mut ay, "carbody_ay_m_s2"), (&mut az, "carbody_az_m_s2")] {
        let abs: Vec<f64> = cols.get(name)?.iter().map(|v| v.abs()).collect();
        best.offer(&abs, 0, None, None);
    }
    let extreme = |b: &Best, limit: Option<f64>, timed: bool| -> Extreme {
        let (max, i, wheelset, side) = b.found.unwrap_or((0.0, 0, None, None));
        let time_s = if timed {
            t[i.min(t.len() - 1)]
        } else {
            f64::NAN
        };
        Extreme {
            max,
            time_s,
            x_m: inputs.start_x_m + inputs.speed_m_s * time_s,
            wheelset,
            side,
            limit,
            passed: limit.map(|l| max <= l),
        }
    };
    let nadal = limits::nadal_limit(inputs.flange_angle_rad, inputs.friction);
    let mut out = RunningSafety {
        y_over_q_2m: extreme(&yq, Some(nadal), true),
        y_over_q_2m_convention: extreme(&yq, Some(limits::Y_OVER_Q_LIMIT), true),
        sum_y_2m_n: extreme(
            &sum_y,
            Some(limits::prudhomme_limit_n(inputs.axle_load_n, 1.0)),
            true,
        ),
        wheel_unloading: extreme(&unload, Some(limits::UNLOADING_LIMIT_CROSSWIND), true),
        flange_contact_s: extreme(&flange, None, false),
        wheelset_lateral_m: extreme(&lateral, None, true),
        carbody_ay_m_s2: extreme(&ay, None, true),
        carbody_az_m_s2: extreme(&az, None, true),
        passed: true,
        window_samples: n,
        inputs: *inputs,
    };
    out.passed = [
        &out.y_over_q_2m,
        &out.y_over_q_2m_convention,
        &out.sum_y_2m_n,
        &out.wheel_unloading,
    ]
    .iter()
    .all(|e| e.passed != Some(false));
    Ok(out)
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

    /// A synthetic run of one wheelset, V = 2 m/s, Δt = 0.1 s (a 2 m window
    /// of 10 samples), written as `timeseries.csv` is.
    pub(crate) fn synthetic_run() -> (String, SafetyInputs) {
        let mut csv = String::from(
            "t,carbody_ay_m_s2,carbody_az_m_s2,ws1_y_m,ws1_left_q_n,ws1_left_y_n,ws1_right_q_n,ws1_right_y_n,iterations\n",
        );
        for k in 0..30 {
            let guided = (10..20).contains(&k);
            let y_left = if guided { 10e3 } else { 0.0 };
            let y_right = if guided { -4e3 } else { 0.0 };
            let q_right = if k == 25 { 4e3 } else { 50e3 };
            let y_ws = if k < 5 { 0.006 } else { 0.0 };
            let ay = if k == 3 { 0.5 } else { 0.0 };
            let az = if k == 7 { -1.2 } else { 0.0 };
            csv.push_str(&format!(
                "{},{ay},{az},{y_ws},50000,{y_left},{q_right},{y_right},3\n",
                k as f64 * 0.1
            ));
        }
        let inputs = SafetyInputs {
            speed_m_s: 2.0,
            start_x_m: -10.0,
            static_wheel_load_n: 50e3,
            axle_load_n: 100e3,
            friction: 0.3,
            flange_angle_rad: 70f64.to_radians(),
            left_onset_m: Some(0.0056),
            right_onset_m: Some(-0.0056),
        };
        (csv, inputs)
    }

    // Reference: the synthetic run by hand. Y/Q of the left wheel is 0.2 for
    // 10 samples (t = 1.0…1.9 s): its 2 m mean peaks at 0.2 when the window
    // ends at 1.9 s (x = −10 + 2 · 1.9 = −6.2 m), against Nadal's 1.341640
    // (γ = 70°, μ = 0.3) and 0.8. ΣY = 10 − 4 = 6 kN over the same samples,
    // against 10 + 100/3 = 43.333 kN. The right wheel drops to 4 kN at 2.5 s:
    // ΔQ/Q₀ = 46/50 = 0.92 > 0.9, failed. The wheelset is beyond the left
    // onset (5.6 mm) for 5 samples: 0.5 s; |az| peaks at 1.2 at 0.7 s.
    #[test]
    fn a_synthetic_run_by_hand() {
        let (csv, inputs) = synthetic_run();
        let a = assess(&csv, &inputs).unwrap();
        assert_eq!(a.window_samples, 10);
        let yq = &a.y_over_q_2m;
        assert!((yq.max - 0.2).abs() < 1e-12, "{yq:?}");
        assert!(
            (yq.time_s - 1.9).abs() < 1e-9 && (yq.x_m + 6.2).abs() < 1e-9,
            "{yq:?}"
        );
        assert_eq!((yq.wheelset, yq.side), (Some(1), Some("left")));
        assert!((yq.limit.unwrap() - 1.341_640).abs() < 1e-6);
        assert_eq!(yq.passed, Some(true));
        assert_eq!(a.y_over_q_2m_convention.limit, Some(0.8));
        assert!((a.sum_y_2m_n.max - 6e3).abs() < 1e-6);
        assert!((a.sum_y_2m_n.limit.unwrap() - 43_333.333).abs() < 1e-2);
        let u = &a.wheel_unloading;
        assert!((u.max - 0.92).abs() < 1e-12 && (u.time_s - 2.5).abs() < 1e-9);
        assert_eq!((u.side, u.passed), (Some("right"), Some(false)));
        assert!(!a.passed, "the unloading fails the run");
        assert!((a.flange_contact_s.max - 0.5).abs() < 1e-12);
        assert_eq!(a.flange_contact_s.side, Some("left"));
        assert!((a.wheelset_lateral_m.max - 0.006).abs() < 1e-15);
        assert!((a.carbody_az_m_s2.max - 1.2).abs() < 1e-15);
        assert!((a.carbody_az_m_s2.time_s - 0.7).abs() < 1e-9);
        assert!((a.carbody_ay_m_s2.max - 0.5).abs() < 1e-15);
    }

    #[test]
    fn what_is_not_a_vehicle_run_is_said() {
        let (_, inputs) = synthetic_run();
        let e = assess("t,x1\n0,1\n0.1,2\n", &inputs).unwrap_err();
        assert!(e.contains("ws1_y_m"), "{e}");
        let e = assess("t,ws1_y_m\n0,abc\n", &inputs).unwrap_err();
        assert!(e.contains("row 1") && e.contains("abc"), "{e}");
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
