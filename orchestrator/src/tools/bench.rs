//! `railbridge bench …`: benchmarks that print figures.
//!
//! `railbridge bench link` measures, in one run on this machine:
//! - the plain zenoh request–reply round trip on loopback (a raw queryable that
//!   echoes its payload, no codec), to another process and to another session in
//!   this process (p50, p90, mean), and to two processes at once (both requests
//!   sent, then both replies awaited: the transport pattern of one
//!   parallel-implicit iteration, with no protocol);
//! - the wall time per coupling iteration of the two-mass oscillator in the
//!   spawned and in-process placements (own sessions, the shared session,
//!   and served directly by the orchestrator without zenoh), for both
//!   coupling schemes;
//! - the cost of TLS with mutual authentication per coupling iteration: the
//!   spawned oscillator over plain TCP and over TLS, runs interleaved, as a
//!   ratio (certificates made for the occasion);
//! - a coupled case (`--case`, by default the paper's `cases/viaduct-gust.toml`
//!   for `--case-seconds` simulated seconds) in the spawned and the three
//!   in-process placements: its real-time factor (simulated time / wall time
//!   of the loop), coupling iterations and round trips per step, and the wall
//!   time per iteration and per round trip against the plain round trip.
//!   The oscillator's lines give the real-time factor and round trips per step
//!   as well (all read from each run's `summary.json`).
//!
//! Round-trip latency on a virtual machine moves by a factor of 3 with the
//! machine's load (CPU idle states), so every coupled run is bracketed by a
//! round-trip measurement just before and just after it, and compared with the
//! mean of the two. The echo server and client poll with the same
//! `--spin-wait-us` window as the nodes and the orchestrator, so the reference
//! is the same transport with the same waiting policy (run with
//! `--spin-wait-us 0` to compare plain blocking waits on both sides). The spawned
//! parallel-implicit runs are also bracketed by the two-process fan-out, which
//! separates what the protocol costs from what the machine's scheduler costs
//! when three processes share its cores. `--repeat N` measures every run N times
//! and prints the median ratios.

use crate::run::{RunOptions, run};
use railbridge_schemas::ids::RunId;
use railbridge_schemas::keys;
use railbridge_schemas::link::{self, LinkConfig, Session};
use std::process::Stdio;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Arguments of `railbridge bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, clap::Subcommand)]
enum What {
    /// Zenoh round trip against the coupling iteration of the oscillator.
    Link {
        /// Timed round trips per measurement.
        #[arg(long, default_value_t = 2000)]
        round_trips: usize,
        /// Steps of each oscillator run.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Polling window of every waiting thread before it blocks, µs (0: block at once).
        #[arg(long, default_value_t = 300)]
        spin_wait_us: u64,
        /// Measure every coupled run this many times and print the median ratios
        /// (round trips on a virtual machine move by a factor of 2 from minute to minute).
        #[arg(long, default_value_t = 1)]
        repeat: usize,
        /// The coupled case run in every placement after the oscillator (default: the
        /// paper's case, `cases/viaduct-gust.toml` under the current directory; the
        /// section is skipped, saying so, when the default is not there).
        #[arg(long)]
        case: Option<std::path::PathBuf>,
        /// Simulated seconds of that case (`run.end_time_s`).
        #[arg(long, default_value_t = 3.0)]
        case_seconds: f64,
    },
    /// How the cost of a coupled case grows with cars, bridge modes and the window.
    Scaling(super::scaling::ScalingArgs),
    /// (internal) the echo server of `bench link`.
    #[command(hide = true)]
    EchoServer {
        #[arg(long)]
        run_id: RunId,
        #[arg(long = "connect", required = true)]
        connect: Vec<String>,
        #[arg(long, default_value_t = 0)]
        spin_wait_us: u64,
    },
}

/// Runs a benchmark.
pub fn run_bench(args: Args) -> anyhow::Result<()> {
    match args.what {
        What::Link {
            round_trips,
            steps,
            spin_wait_us,
            repeat,
            case,
            case_seconds,
        } => link_bench(
            round_trips,
            steps,
            Duration::from_micros(spin_wait_us),
            repeat,
            CoupledCase::from_args(case, case_seconds)?,
        ),
        What::Scaling(a) => super::scaling::run_scaling(a),
        What::EchoServer {
            run_id,
            connect,
            spin_wait_us,
        } => {
            let session = link::open_session(&LinkConfig::connect_to(connect))?;
            serve_echo(&session, &run_id, Duration::from_micros(spin_wait_us))
        }
    }
}

/// Polls `poll` for up to `window` (yielding between polls), as the link does.
fn spin<T>(window: Duration, mut poll: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < window {
        if let Some(t) = poll() {
            return Some(t);
        }
        std::thread::yield_now();
    }
    None
}

fn serve_echo(session: &Session, run: &RunId, spin_wait: Duration) -> anyhow::Result<()> {
    let q = session
        .declare_queryable(keys::bench_echo(run))
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let idle = Instant::now();
    let mut last = idle;
    loop {
        let polled = spin(spin_wait, || q.try_recv().ok().flatten());
        match polled.map_or_else(
            || q.recv_timeout(Duration::from_millis(100)),
            |x| Ok(Some(x)),
        ) {
            Ok(Some(query)) => {
                last = Instant::now();
                let payload = query
                    .payload()
                    .map(|p| p.to_bytes().into_owned())
                    .unwrap_or_default();
                if payload == b"stop" {
                    query
                        .reply(query.key_expr().clone(), payload)
                        .wait()
                        .map_err(|e| anyhow::anyhow!("{e}"))?;
                    return Ok(());
                }
                query
                    .reply(query.key_expr().clone(), payload)
                    .wait()
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
            }
            Ok(None) if last.elapsed() > Duration::from_secs(120) => {
                anyhow::bail!("echo server idle for 120 s")
            }
            Ok(None) => {}
            Err(e) => anyhow::bail!("{e}"),
        }
    }
}

fn echo_once(
    session: &Session,
    run: &RunId,
    payload: &[u8],
    spin_wait: Duration,
) -> anyhow::Result<Vec<u8>> {
    let replies = echo_send(session, run, payload)?;
    echo_wait(replies, spin_wait)
}

type EchoReplies = zenoh::handlers::FifoChannelHandler<zenoh::query::Reply>;

fn echo_send(session: &Session, run: &RunId, payload: &[u8]) -> anyhow::Result<EchoReplies> {
    use zenoh::qos::CongestionControl;
    session
        .get(keys::bench_echo(run))
        .payload(payload.to_vec())
        .congestion_control(CongestionControl::Block)
        .express(true)
        .consolidation(zenoh::query::ConsolidationMode::None)
        .timeout(Duration::from_secs(5))
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))
}

fn echo_wait(replies: EchoReplies, spin_wait: Duration) -> anyhow::Result<Vec<u8>> {
    let reply = match spin(spin_wait, || replies.try_recv().ok().flatten()) {
        Some(r) => r,
        None => replies
            .recv()
            .map_err(|e| anyhow::anyhow!("no echo: {e}"))?,
    };
    let sample = reply
        .into_result()
        .map_err(|e| anyhow::anyhow!("echo error: {e:?}"))?;
    Ok(sample.payload().to_bytes().into_owned())
}

/// Round-trip percentiles, µs.
#[derive(Debug, Clone, Copy)]
pub struct RoundTrip {
    /// Median.
    pub p50_us: f64,
    /// 90th percentile.
    pub p90_us: f64,
    /// Mean.
    pub mean_us: f64,
}

fn wait_for_echo(session: &Session, run: &RunId) -> anyhow::Result<()> {
    // Wait (bounded) until the echo server answers.
    let deadline = Instant::now() + Duration::from_secs(20);
    while echo_once(session, run, b"ping", Duration::ZERO).is_err() {
        anyhow::ensure!(
            Instant::now() < deadline,
            "the echo server did not answer within 20 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(())
}

/// Round trips to every echo server of `runs` at once: all requests are sent,
/// then every reply awaited (one server: a plain round trip).
fn measure_round_trip(
    session: &Session,
    runs: &[&RunId],
    n: usize,
    spin_wait: Duration,
) -> anyhow::Result<RoundTrip> {
    let payload = vec![0u8; 48]; // about the size of one oscillator request
    let once = || -> anyhow::Result<()> {
        let pending = runs
            .iter()
            .map(|run| echo_send(session, run, &payload))
            .collect::<anyhow::Result<Vec<_>>>()?;
        for replies in pending {
            echo_wait(replies, spin_wait)?;
        }
        Ok(())
    };
    for _ in 0..200 {
        once()?;
    }
    let mut us = Vec::with_capacity(n);
    for _ in 0..n {
        let t = Instant::now();
        once()?;
        us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    us.sort_by(f64::total_cmp);
    let mean_us = us.iter().sum::<f64>() / n as f64;
    Ok(RoundTrip {
        p50_us: us[n / 2],
        p90_us: us[n * 9 / 10],
        mean_us,
    })
}

fn oscillator_case(steps: u64, scheme: &str, session: &str, spin_wait: Duration) -> String {
    // Aitken's single ω suits the one dominant eigenvalue of a Gauss–Seidel
    // iteration, not the ± pair of a Jacobi (parallel) one: plain iteration there.
    let acceleration = if scheme == "parallel-implicit" {
        r#"{ kind = "none" }"#
    } else {
        r#"{ kind = "aitken", initial_relaxation = 0.5 }"#
    };
    format!(
        r#"[run]
problem = "two-mass-oscillator"
time_step_s = 0.001
end_time_s = {end}
alpha = 0.0

[coupling]
scheme = "{scheme}"
max_iterations = 100
absolute_tolerance = 1e-12
relative_tolerance = 1e-12
convergence = "any"
acceleration = {acceleration}

[placement]
in_process_session = "{session}"
spin_wait_us = {spin}

[oscillator]
mass1_kg = 1.0
mass2_kg = 2.0
stiffness1_n_per_m = 100.0
stiffness2_n_per_m = 200.0
coupling_stiffness_n_per_m = 50.0
initial = {{ x1_m = 0.01, v1_m_s = 0.0, x2_m = 0.0, v2_m_s = 0.0 }}
"#,
        end = steps as f64 * 0.001,
        spin = spin_wait.as_micros()
    )
}

/// The coupled case of `bench link` (`--case`, `--case-seconds`).
struct CoupledCase {
    /// The case file, or why there is none.
    path: Result<std::path::PathBuf, String>,
    /// Simulated seconds.
    seconds: f64,
}

/// Where `bench link` looks for the paper's case when `--case` is not given.
const DEFAULT_BENCH_CASE: &str = "cases/viaduct-gust.toml";

impl CoupledCase {
    fn from_args(case: Option<std::path::PathBuf>, seconds: f64) -> anyhow::Result<Self> {
        anyhow::ensure!(
            seconds.is_finite() && seconds > 0.0,
            "--case-seconds: expected a positive number of seconds, got {seconds}"
        );
        let path = match case {
            Some(p) if p.is_file() => Ok(p),
            Some(p) => anyhow::bail!("--case {}: no such file", p.display()),
            None if std::path::Path::new(DEFAULT_BENCH_CASE).is_file() => {
                Ok(DEFAULT_BENCH_CASE.into())
            }
            None => Err(format!(
                "{DEFAULT_BENCH_CASE} is not under the current directory (name a case with --case)"
            )),
        };
        Ok(Self { path, seconds })
    }
}

/// `--set KEY=VALUE` overrides of a benchmark's runs, from their text.
pub(crate) fn overrides(set: &[String]) -> anyhow::Result<Vec<crate::run::case::Override>> {
    set.iter()
        .map(|s| s.parse().map_err(|e: String| anyhow::anyhow!(e)))
        .collect()
}

/// The figures of a finished run that its `summary.json` holds.
pub(crate) struct SummaryFigures {
    /// Simulated time / wall time of the loop.
    pub real_time_factor: f64,
    /// Exchanges with the nodes (each a set of requests in flight together).
    pub round_trips: f64,
    /// Steps done.
    pub steps: f64,
    /// Mean coupling iterations per step.
    pub iterations_mean: f64,
}

impl SummaryFigures {
    /// Reads `out_dir/summary.json`.
    pub(crate) fn read(out_dir: &std::path::Path) -> anyhow::Result<Self> {
        let path = out_dir.join("summary.json");
        let text = std::fs::read_to_string(&path)?;
        let v: serde_json::Value = serde_json::from_str(&text)?;
        let number = |key: &str| {
            v[key]
                .as_f64()
                .ok_or_else(|| anyhow::anyhow!("{}: no number `{key}`", path.display()))
        };
        Ok(Self {
            real_time_factor: number("real_time_factor")?,
            round_trips: number("round_trips")?,
            steps: number("steps_completed")?,
            iterations_mean: number("iterations_mean")?,
        })
    }
}

fn link_bench(
    round_trips: usize,
    steps: u64,
    spin_wait: Duration,
    repeat: usize,
    coupled: CoupledCase,
) -> anyhow::Result<()> {
    anyhow::ensure!(round_trips >= 10, "--round-trips must be at least 10");
    anyhow::ensure!(repeat >= 1, "--repeat must be at least 1");
    let session = link::open_session(&LinkConfig::loopback_listener())?;
    let endpoints = link::listening_endpoints(&session);

    // Echo server in another process, and on another session in this process;
    // both stay up for the whole benchmark.
    let spawn_echo = |run: &RunId| {
        std::process::Command::new(std::env::current_exe()?)
            .args(["bench", "echo-server", "--run-id", run.as_str()])
            .args(endpoints.iter().flat_map(|e| ["--connect", e.as_str()]))
            .args(["--spin-wait-us", &spin_wait.as_micros().to_string()])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
    };
    let (echo_process, echo_process2) = (RunId::fresh(), RunId::fresh());
    let mut children = [spawn_echo(&echo_process)?, spawn_echo(&echo_process2)?];
    let echo_thread = RunId::fresh();
    let (r2, eps) = (echo_thread.clone(), endpoints.clone());
    let server = std::thread::spawn(move || -> anyhow::Result<()> {
        let s = link::open_session(&LinkConfig::connect_to(eps))?;
        serve_echo(&s, &r2, spin_wait)
    });
    let result = (|| -> anyhow::Result<()> {
        wait_for_echo(&session, &echo_process)?;
        wait_for_echo(&session, &echo_process2)?;
        wait_for_echo(&session, &echo_thread)?;
        let rtt = |run: &RunId| measure_round_trip(&session, &[run], round_trips, spin_wait);

        println!(
            "railbridge bench link — {round_trips} round trips per measurement, oscillator runs of \
             {steps} steps, polling window {} µs",
            spin_wait.as_micros()
        );
        println!();
        println!("plain zenoh request-reply round trip on loopback (48-byte payload):");
        for (name, run) in [
            ("to another process", &echo_process),
            ("to another session, same process", &echo_thread),
        ] {
            let r = rtt(run)?;
            println!(
                "  {name:<34} p50 {:>8.1} µs   p90 {:>8.1} µs   mean {:>8.1} µs",
                r.p50_us, r.p90_us, r.mean_us
            );
        }
        let r = measure_round_trip(
            &session,
            &[&echo_process, &echo_process2],
            round_trips,
            spin_wait,
        )?;
        println!(
            "  {:<34} p50 {:>8.1} µs   p90 {:>8.1} µs   mean {:>8.1} µs",
            "to two processes at once", r.p50_us, r.p90_us, r.mean_us
        );
        println!();
        println!(
            "two-mass oscillator, wall time per coupling iteration (loop only), against the p50 \
             round trip measured just before and just after the run (same placement):"
        );
        let dir = tempdir()?;
        use crate::run::placement::PlacementMode::{InProcess, Spawned};
        let mut ratios: Vec<Ratios> = Vec::new();
        for rep in 0..repeat {
            for scheme in ["serial-implicit", "parallel-implicit"] {
                // Serial: two stages, so two sequential round trips per iteration;
                // parallel: both requests at once, one round trip.
                let trips = if scheme == "serial-implicit" {
                    2.0
                } else {
                    1.0
                };
                for (mode, session_kind, label) in [
                    (Spawned, "own", "spawned"),
                    (InProcess, "own", "in-process (own sessions)"),
                    (InProcess, "shared", "in-process (shared session)"),
                    (InProcess, "direct", "in-process (direct)"),
                ] {
                    let case_path = dir.join(format!("bench-{scheme}-{session_kind}.toml"));
                    std::fs::write(
                        &case_path,
                        oscillator_case(steps, scheme, session_kind, spin_wait),
                    )?;
                    let out_dir =
                        dir.join(format!("out-{scheme}-{}-{session_kind}-{rep}", mode.name()));
                    let reference_run = if mode == Spawned {
                        &echo_process
                    } else {
                        &echo_thread
                    };
                    // The parallel scheme's own transport pattern: one request to each
                    // of two processes at once.
                    let fan_out = mode == Spawned && scheme == "parallel-implicit";
                    let fan = || {
                        measure_round_trip(
                            &session,
                            &[&echo_process, &echo_process2],
                            round_trips,
                            spin_wait,
                        )
                    };
                    let fan_before = if fan_out { Some(fan()?) } else { None };
                    let before = rtt(reference_run)?;
                    let stats = run(&RunOptions {
                        placement: Some(mode),
                        ..RunOptions::new(case_path, out_dir.clone())
                    })?;
                    let after = rtt(reference_run)?;
                    let fan_after = if fan_out { Some(fan()?) } else { None };
                    let reference = 0.5 * (before.p50_us + after.p50_us);
                    let per_iter = stats.loop_wall_s * 1e6 / stats.iterations as f64;
                    let figures = SummaryFigures::read(&out_dir)?;
                    let mut line = format!(
                        "  {scheme:<18} {label:<28} {per_iter:>8.1} µs/iteration  ({:.2} iterations/step, \
                         {:.2} round trips/step, {:.2} × real time; \
                         reference {:.1} → {:.1} µs; {:.2} × per iteration, {:.2} × per round trip",
                        stats.iterations as f64 / (stats.steps + 1) as f64,
                        figures.round_trips / figures.steps.max(1.0),
                        figures.real_time_factor,
                        before.p50_us,
                        after.p50_us,
                        per_iter / reference,
                        per_iter / (trips * reference)
                    );
                    let mut fan_ratio = None;
                    if let (Some(b), Some(a)) = (fan_before, fan_after) {
                        let r = per_iter / (0.5 * (b.p50_us + a.p50_us));
                        line.push_str(&format!(
                            "; fan-out {:.1} → {:.1} µs, {r:.2} × the fan-out",
                            b.p50_us, a.p50_us
                        ));
                        fan_ratio = Some(r);
                    }
                    println!("{line})");
                    let entry = match ratios
                        .iter_mut()
                        .position(|r| r.scheme == scheme && r.label == label)
                    {
                        Some(i) => &mut ratios[i],
                        None => {
                            ratios.push(Ratios {
                                scheme,
                                label,
                                trips,
                                to_round_trip: Vec::new(),
                                to_fan_out: Vec::new(),
                            });
                            ratios.last_mut().expect("just pushed")
                        }
                    };
                    entry.to_round_trip.push(per_iter / reference);
                    entry.to_fan_out.extend(fan_ratio);
                }
            }
        }
        if repeat > 1 {
            println!();
            println!("medians over {repeat} repetitions, per iteration:");
            for Ratios {
                scheme,
                label,
                trips,
                to_round_trip: to_rtt,
                to_fan_out: to_fan,
            } in &mut ratios
            {
                let m = median(to_rtt);
                let mut line = format!(
                    "  {scheme:<18} {label:<28} {m:.2} × the round trip ({:.2} × per round trip)",
                    m / *trips
                );
                if !to_fan.is_empty() {
                    line.push_str(&format!(", {:.2} × the fan-out", median(to_fan)));
                }
                println!("{line}");
            }
        }
        tls_cost(&dir, steps, spin_wait, repeat)?;
        println!();
        println!(
            "targets: spawned ≤ 1.5 × one plain round trip per iteration; in-process ≤ 30 µs per iteration"
        );
        coupled_case(
            &dir,
            &coupled,
            spin_wait,
            &mut |run| rtt(run),
            &echo_process,
            &echo_thread,
        )?;
        let _ = std::fs::remove_dir_all(&dir);
        Ok(())
    })();
    for run in [&echo_process, &echo_process2, &echo_thread] {
        let _ = echo_once(&session, run, b"stop", Duration::ZERO);
    }
    for child in &mut children {
        let _ = child.wait();
    }
    let _ = server.join();
    result
}

/// `bench link`'s last section: the coupled case (the paper's, by default)
/// in every placement, with its real-time factor and round trips, each run
/// bracketed by the round trip of its placement.
fn coupled_case(
    dir: &std::path::Path,
    coupled: &CoupledCase,
    spin_wait: Duration,
    rtt: &mut dyn FnMut(&RunId) -> anyhow::Result<RoundTrip>,
    echo_process: &RunId,
    echo_thread: &RunId,
) -> anyhow::Result<()> {
    use crate::run::placement::PlacementMode::{InProcess, Spawned};
    println!();
    let path = match &coupled.path {
        Ok(p) => p,
        Err(why) => {
            println!("coupled case: skipped, {why}");
            return Ok(());
        }
    };
    println!(
        "{}, {} s simulated: real-time factor (simulated time / wall time of the loop; > 1 is \
         faster than real time), coupling iterations and round trips per step:",
        path.display(),
        coupled.seconds
    );
    for (mode, session, label) in [
        (Spawned, "own", "spawned"),
        (InProcess, "own", "in-process (own sessions)"),
        (InProcess, "shared", "in-process (shared session)"),
        (InProcess, "direct", "in-process (direct)"),
    ] {
        let set = overrides(&[
            format!("run.end_time_s={}", coupled.seconds),
            format!("placement.in_process_session=\"{session}\""),
            format!("placement.spin_wait_us={}", spin_wait.as_micros()),
        ])?;
        let out_dir = dir.join(format!("case-{}-{session}", mode.name()));
        let reference_run = if mode == Spawned {
            echo_process
        } else {
            echo_thread
        };
        let before = rtt(reference_run)?;
        let stats = run(&RunOptions {
            placement: Some(mode),
            set,
            ..RunOptions::new(path.clone(), out_dir.clone())
        })?;
        let after = rtt(reference_run)?;
        let f = SummaryFigures::read(&out_dir)?;
        let per_iter = stats.loop_wall_s * 1e6 / stats.iterations as f64;
        let per_trip = stats.loop_wall_s * 1e6 / f.round_trips.max(1.0);
        println!(
            "  {label:<28} {:>6.2} × real time  {:.2} iterations/step  {:.2} round trips/step  \
             {:>7.1} µs/iteration  {:>7.1} µs/round trip (reference {:.1} → {:.1} µs)",
            f.real_time_factor,
            f.iterations_mean,
            f.round_trips / f.steps.max(1.0),
            per_iter,
            per_trip,
            before.p50_us,
            after.p50_us
        );
    }
    println!(
        "  targets: in-process ≥ 10 × real time, spawned ≥ 2 × real time, ≤ 1.5 iterations/step"
    );
    Ok(())
}

/// The cost of TLS per coupling iteration: the spawned serial-implicit
/// oscillator over plain TCP and over zenoh's TLS transport with mutual
/// authentication (certificates made for the occasion), runs interleaved so
/// that both see the same machine, and the median of the pairwise ratios.
fn tls_cost(
    dir: &std::path::Path,
    steps: u64,
    spin_wait: Duration,
    repeat: usize,
) -> anyhow::Result<()> {
    println!();
    println!(
        "TLS (mutual authentication) against plain TCP, spawned serial-implicit oscillator, \
         runs interleaved, wall time per coupling iteration (loop only):"
    );
    let ca = super::certs::TestCa::new(&dir.join("pki"), "bench")?;
    let files = ca.issue("orchestrator", &["localhost", "127.0.0.1"])?;
    let case_path = dir.join("bench-tls.toml");
    std::fs::write(
        &case_path,
        oscillator_case(steps, "serial-implicit", "own", spin_wait),
    )?;
    // Each run is a `railbridge run` of its own: in one process, a plain-TCP
    // zenoh session opened after a TLS one was seen to lose a query now and
    // then (zenoh 1.10.2), and one run per process is how runs are made anyway.
    let per_iteration = |tls: bool, i: usize| -> anyhow::Result<f64> {
        let out = dir.join(format!("out-tls-{tls}-{i}"));
        let mut cmd = std::process::Command::new(std::env::current_exe()?);
        cmd.arg("run")
            .arg(&case_path)
            .arg("--out")
            .arg(&out)
            .args(["--placement", "spawned"]);
        if tls {
            cmd.args(["--listen", "tls/127.0.0.1:0"])
                .arg("--tls-ca")
                .arg(&files.ca_file)
                .arg("--tls-cert")
                .arg(&files.cert_file)
                .arg("--tls-key")
                .arg(&files.key_file);
        }
        let done = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .output()?;
        anyhow::ensure!(
            done.status.success(),
            "the benchmark run {} failed: {}",
            out.display(),
            String::from_utf8_lossy(&done.stderr).trim()
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json"))?)?;
        let wall = summary["loop_wall_time_s"].as_f64().unwrap_or(f64::NAN);
        let iterations = summary["iterations_total"].as_f64().unwrap_or(f64::NAN);
        Ok(wall * 1e6 / iterations)
    };
    let mut ratios = Vec::new();
    for i in 0..repeat.max(3) {
        let tcp = per_iteration(false, i)?;
        let tls = per_iteration(true, i)?;
        println!(
            "  tcp {tcp:>8.1} µs/iteration   tls {tls:>8.1} µs/iteration   ratio {:.3}",
            tls / tcp
        );
        ratios.push(tls / tcp);
    }
    println!(
        "  median ratio TLS / TCP per coupling iteration: {:.3} ({} pairs)",
        median(&mut ratios),
        ratios.len()
    );
    Ok(())
}

/// The per-iteration ratios of one (scheme, placement) over the repetitions.
struct Ratios {
    scheme: &'static str,
    label: &'static str,
    /// Sequential round trips per iteration (2 serial, 1 parallel).
    trips: f64,
    /// To the bracketing plain round trip.
    to_round_trip: Vec<f64>,
    /// To the bracketing fan-out to two processes (spawned parallel only).
    to_fan_out: Vec<f64>,
}

/// The median of `v` (sorted in place); `v` is not empty.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

pub(crate) fn tempdir() -> anyhow::Result<std::path::PathBuf> {
    let dir = std::env::temp_dir().join(format!("railbridge-bench-{}", RunId::fresh()));
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}
