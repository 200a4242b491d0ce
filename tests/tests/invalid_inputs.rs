//! Bad input gets a clear error: every fixture of `tests/fixtures/invalid/`
//! (a complete input that is wrong in exactly one way; see the README there)
//! is given to `railbridge validate` (or `railbridge run`), which must exit
//! with the fixture's `expect-exit` code, name the file and the
//! `expect-key` on stderr, never panic, never write colour codes into a pipe,
//! never report success, and finish within [`TIME_LIMIT`]. Every failing
//! fixture is reported, one line each, in one assertion message.

use railbridge_tests::railbridge_bin;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A fixture still running after this is killed (with its process group).
const TIME_LIMIT: Duration = Duration::from_secs(60);

/// Address space allowed to a fixture's processes: a bad input that makes
/// railbridge allocate without bound (e.g. 1 µm FE elements) then fails
/// instead of bringing the machine down.
const ADDRESS_SPACE_LIMIT_BYTES: u64 = 4 << 30;

/// Fewest fixtures the suite may have.
const MIN_FIXTURES: usize = 40;

/// Most `command: run` fixtures (each starts processes).
const MAX_RUN_FIXTURES: usize = 8;

/// Longest stderr quoted for one failing fixture, characters.
const STDERR_QUOTE_CHARS: usize = 1200;

/// What `railbridge` is asked to do with a fixture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verb {
    /// `railbridge validate FIXTURE`.
    Validate,
    /// `railbridge run FIXTURE --out TEMPDIR/out`.
    Run,
}

/// A fixture and what its header expects.
#[derive(Debug)]
struct Fixture {
    path: PathBuf,
    name: String,
    expect_exit: i32,
    expect_key: String,
    verb: Verb,
    args: Vec<String>,
    names_file: bool,
}

/// Reads the header of `path`: the leading `# name: value` lines.
fn parse_fixture(path: &Path) -> Result<Fixture, String> {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or("not a UTF-8 file name")?
        .to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read it: {e}"))?;
    let mut expect_exit = None;
    let mut expect_key = None;
    let mut why = None;
    let mut verb = Verb::Validate;
    let mut args = Vec::new();
    let mut names_file = true;
    for line in text.lines() {
        let Some((field, value)) = line
            .strip_prefix("# ")
            .and_then(|l| l.split_once(": "))
            .filter(|(f, _)| {
                !f.is_empty() && f.chars().all(|c| c.is_ascii_lowercase() || c == '-')
            })
        else {
            break;
        };
        let value = value.trim();
        match field {
            "expect-exit" => {
                expect_exit = Some(
                    value
                        .parse::<i32>()
                        .map_err(|e| format!("header `expect-exit: {value}`: {e}"))?,
                )
            }
            "expect-key" if !value.is_empty() => expect_key = Some(value.to_string()),
            "command" => {
                verb = match value {
                    "validate" => Verb::Validate,
                    "run" => Verb::Run,
                    other => {
                        return Err(format!(
                            "header `command: {other}`: expected `validate` or `run`"
                        ));
                    }
                }
            }
            "args" => args = value.split_whitespace().map(String::from).collect(),
            "expect-file" => {
                names_file = match value {
                    "yes" => true,
                    "no" => false,
                    other => {
                        return Err(format!(
                            "header `expect-file: {other}`: expected `yes` or `no`"
                        ));
                    }
                }
            }
            "why" if !value.is_empty() => why = Some(()),
            other => {
                return Err(format!(
                    "header field `{other}`: expected expect-exit, expect-key, command, args, \
                     expect-file or why (each with a value)"
                ));
            }
        }
    }
    let missing = |f: &str| format!("the header has no `# {f}: …` line");
    why.ok_or_else(|| missing("why"))?;
    Ok(Fixture {
        path: path.to_path_buf(),
        name,
        expect_exit: expect_exit.ok_or_else(|| missing("expect-exit"))?,
        expect_key: expect_key.ok_or_else(|| missing("expect-key"))?,
        verb,
        args,
        names_file,
    })
}

/// What one fixture's command did.
struct Outcome {
    /// Exit code, or `None` if a signal ended it.
    code: Option<i32>,
    /// The signal that ended it, if one did.
    signal: Option<i32>,
    stdout: String,
    stderr: String,
    elapsed: Duration,
    timed_out: bool,
    /// `summary.json` of a run, if it wrote one.
    summary: Option<String>,
}

/// Reads a pipe to its end on its own thread.
fn drain(pipe: impl Read + Send + 'static) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let mut pipe = pipe;
        let _ = pipe.read_to_end(&mut bytes);
        String::from_utf8_lossy(&bytes).into_owned()
    })
}

/// Runs the fixture's command in a scratch directory, in its own process
/// group with a bounded address space, killing the group after [`TIME_LIMIT`].
fn execute(f: &Fixture) -> Result<Outcome, String> {
    use std::os::unix::process::{CommandExt as _, ExitStatusExt as _};
    let scratch = tempfile::tempdir().map_err(|e| format!("no scratch directory: {e}"))?;
    let out_dir = scratch.path().join("out");
    let mut cmd = Command::new(railbridge_bin());
    match f.verb {
        Verb::Validate => {
            cmd.arg("validate").arg(&f.path);
        }
        Verb::Run => {
            cmd.arg("run").arg(&f.path).arg("--out").arg(&out_dir);
        }
    }
    cmd.args(&f.args)
        .current_dir(scratch.path())
        // Colour must stay off into a pipe whatever the caller's terminal
        // settings; and the default log level, whatever the caller's.
        .env_remove("NO_COLOR")
        .env_remove("CLICOLOR_FORCE")
        .env_remove("RAILBRIDGE_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    // SAFETY: between fork and exec the closure only calls setpgid(2) and
    // setrlimit(2), which are async-signal-safe, and touches no memory of
    // the parent beyond the stack value it passes.
    unsafe {
        cmd.pre_exec(|| {
            if libc::setpgid(0, 0) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            let limit = libc::rlimit {
                rlim_cur: ADDRESS_SPACE_LIMIT_BYTES as libc::rlim_t,
                rlim_max: ADDRESS_SPACE_LIMIT_BYTES as libc::rlim_t,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let start = Instant::now();
    let mut child = cmd
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", railbridge_bin().display()))?;
    let stdout = drain(child.stdout.take().expect("piped"));
    let stderr = drain(child.stderr.take().expect("piped"));
    let pgid = child.id() as libc::pid_t;
    let mut timed_out = false;
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if start.elapsed() > TIME_LIMIT => {
                timed_out = true;
                // SAFETY: kill(2) on the process group this fixture's child
                // leads (set up in pre_exec); no memory is involved.
                unsafe { libc::kill(-pgid, libc::SIGKILL) };
                break child.wait().map_err(|e| format!("wait: {e}"))?;
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(format!("wait: {e}")),
        }
    };
    let elapsed = start.elapsed();
    if f.verb == Verb::Run {
        // Whatever the run left behind in its group (a spawned node) goes too.
        // SAFETY: as above; the group is this fixture's own.
        unsafe { libc::kill(-pgid, libc::SIGKILL) };
    }
    Ok(Outcome {
        code: status.code(),
        signal: status.signal(),
        stdout: stdout.join().unwrap_or_default(),
        stderr: stderr.join().unwrap_or_default(),
        elapsed,
        timed_out,
        summary: std::fs::read_to_string(out_dir.join("summary.json")).ok(),
    })
}

/// Everything wrong with what a fixture's command did (empty: it passed).
fn problems(f: &Fixture, o: &Outcome) -> Vec<String> {
    let mut p = Vec::new();
    if o.timed_out {
        p.push(format!("still running after {TIME_LIMIT:?}, killed"));
    }
    if o.code != Some(f.expect_exit) {
        let got = match (o.code, o.signal) {
            (Some(c), _) => format!("exit {c}"),
            (None, Some(s)) => format!("killed by signal {s}"),
            (None, None) => "no exit code".to_string(),
        };
        p.push(format!("{got}, expected exit {}", f.expect_exit));
    }
    if f.names_file && !o.stderr.contains(&f.name) {
        p.push("stderr does not name the file".to_string());
    }
    if !o.stderr.contains(&f.expect_key) {
        p.push(format!("stderr does not name `{}`", f.expect_key));
    }
    if o.stderr.contains("panicked") {
        p.push("panicked".to_string());
    }
    if o.stderr.contains('\x1b') || o.stdout.contains('\x1b') {
        p.push("ANSI escape codes in a pipe".to_string());
    }
    // Our own message (the `error:` line; zenoh's log lines are theirs) reads
    // cleanly: no run of spaces from a broken line continuation, and the
    // same key not named twice in a row.
    if let Some(line) = o.stderr.lines().find(|l| l.starts_with("error: ")) {
        if line.contains("  ") {
            p.push("a run of spaces in the message".to_string());
        }
        let keys: Vec<&str> = line.split('`').skip(1).step_by(2).collect();
        if keys.windows(2).any(|w| w[0] == w[1]) {
            p.push("the message names the same thing twice in a row".to_string());
        }
    }
    if o.stdout.lines().any(|l| l.contains(": valid (")) {
        p.push("stdout reports the file valid".to_string());
    }
    if o.stderr.contains("coupling iterations in") && o.stderr.contains("results in") {
        p.push("stderr reports a finished run".to_string());
    }
    if o.summary
        .as_deref()
        .is_some_and(|s| s.contains("\"completed\": true") || s.contains("\"completed\":true"))
    {
        p.push("summary.json reports a completed run".to_string());
    }
    p
}

/// `s` on one line, at most [`STDERR_QUOTE_CHARS`] characters.
fn one_line(s: &str) -> String {
    let flat = s.trim().replace('\n', " ⏎ ").replace('\x1b', "<ESC>");
    if flat.chars().count() > STDERR_QUOTE_CHARS {
        let cut: String = flat.chars().take(STDERR_QUOTE_CHARS).collect();
        format!("{cut} …")
    } else {
        flat
    }
}

#[test]
fn every_invalid_input_is_refused_with_exit_code_2_naming_the_file_and_the_key() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/invalid");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    assert!(
        paths.len() >= MIN_FIXTURES,
        "only {} fixtures in {} (at least {MIN_FIXTURES})",
        paths.len(),
        dir.display()
    );

    let mut failures: Vec<String> = Vec::new();
    let mut fixtures = Vec::new();
    for path in &paths {
        match parse_fixture(path) {
            Ok(f) => fixtures.push(f),
            Err(e) => failures.push(format!("{}: bad fixture: {e}", path.display())),
        }
    }
    let runs = fixtures.iter().filter(|f| f.verb == Verb::Run).count();
    assert!(
        runs <= MAX_RUN_FIXTURES,
        "{runs} `command: run` fixtures: at most {MAX_RUN_FIXTURES} (each starts processes; \
         use validate)"
    );

    // A few at a time: most take milliseconds, a hanging one must not hold
    // up the others.
    let workers = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .clamp(2, 4);
    let next = Mutex::new(fixtures.iter());
    let results = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let Some(f) = next.lock().unwrap_or_else(|p| p.into_inner()).next() else {
                        break;
                    };
                    let line = match execute(f) {
                        Ok(o) => {
                            let p = problems(f, &o);
                            (!p.is_empty()).then(|| {
                                format!(
                                    "{}: {} ({:.1} s) — stderr: {}",
                                    f.name,
                                    p.join("; "),
                                    o.elapsed.as_secs_f64(),
                                    one_line(&o.stderr)
                                )
                            })
                        }
                        Err(e) => Some(format!("{}: {e}", f.name)),
                    };
                    if let Some(line) = line {
                        results.lock().unwrap_or_else(|p| p.into_inner()).push(line);
                    }
                }
            });
        }
    });
    failures.extend(results.into_inner().unwrap_or_else(|p| p.into_inner()));
    failures.sort();
    assert!(
        failures.is_empty(),
        "{} of {} invalid-input fixtures in {} failed:\n{}",
        failures.len(),
        paths.len(),
        dir.display(),
        failures.join("\n")
    );
}
