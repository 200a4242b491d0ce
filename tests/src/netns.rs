//! Separate network hosts for distributed-run tests: Linux network
//! namespaces, one per host, each with its own IPv4 address, and the
//! processes of a run started inside them with `ip netns exec`.
//!
//! Two topologies:
//!
//! - [`NetNs::switched`]: every host on one private /24 (`10.213.K.0/24`),
//!   its `eth0` a veth whose peer is a port of a Linux bridge `br0` living in
//!   a "switch" namespace of its own. Host i has `10.213.K.(i+1)`.
//! - [`NetNs::hub`]: a star around one hub host (a zenoh router, say). Each
//!   spoke is joined to the hub by its own veth pair on its own /30
//!   (`10.213.K.(4i+1)` at the hub, `10.213.K.(4i+2)` at spoke i); the hub's
//!   service address `10.213.K.254/32` sits on the hub's `lo`, and each spoke
//!   has a single route, to that address over its link. The spokes have no
//!   route to each other at all: whatever passes between them goes through a
//!   process on the hub.
//!
//! Every name is unique to the process and the test (`rb<pid>-<tag>-<host>`),
//! every address lives inside namespaces made here, and K comes from a
//! process-wide counter (the namespaces isolate the tests anyway). Dropping
//! the [`NetNs`] kills every process started in it and deletes every
//! namespace (the veths die with them), also when the test panics. A
//! namespace left over by a crashed run of the same name is deleted before
//! it is made again, and namespaces of this scheme whose process is gone are
//! swept once per process.
//!
//! Processes: [`NetNs::spawn`] runs `ip netns exec NS program args…`;
//! [`NetNs::start_run`] starts `railbridge run` that way (the orchestrator
//! in its own host, as [`crate::ExternalRun`] does on this machine) and
//! [`NetNs::start_node`] a printed `railbridge node …` command verbatim.
//! Every wait is bounded. A child also gets SIGKILL when the thread that
//! started it ends (`PR_SET_PDEATHSIG`), so start them from the test's own
//! thread; nothing then outlives a test process that is killed.
//!
//! Whether namespaces can be used at all: [`netns_available`], or
//! [`netns_or_skip`], which prints `SKIPPED …` and returns false — or panics
//! when `RAILBRIDGE_REQUIRE_NETNS=1` (CI), so that a skip there is a failure.

use std::ffi::OsStr;
use std::io::{BufRead, BufReader, Read};
use std::net::Ipv4Addr;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The longest any single `ip` command may take.
const IP_TIMEOUT: Duration = Duration::from_secs(20);

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The `ip` program (iproute2): `ip` on the PATH, else /usr/sbin/ip or
/// /sbin/ip (not always on a non-login root's PATH).
pub fn ip_program() -> &'static OsStr {
    static IP: OnceLock<&'static str> = OnceLock::new();
    OsStr::new(IP.get_or_init(|| {
        ["ip", "/usr/sbin/ip", "/sbin/ip"]
            .into_iter()
            .find(|p| {
                Command::new(p)
                    .arg("-V")
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .status()
                    .is_ok_and(|s| s.success())
            })
            .unwrap_or("ip")
    }))
}

/// Runs `ip ARGS…`, waiting at most [`IP_TIMEOUT`]: its stdout, or a message
/// with its stderr.
pub fn ip(args: &[&str]) -> Result<String, String> {
    let mut cmd = Command::new(ip_program());
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let what = format!("ip {}", args.join(" "));
    let mut child = cmd
        .spawn()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    let start = Instant::now();
    // Bounded: ip's output is small, so it cannot block on a full pipe.
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if start.elapsed() < IP_TIMEOUT => {
                std::thread::sleep(Duration::from_millis(2))
            }
            Ok(None) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("{what}: no answer within {IP_TIMEOUT:?}"));
            }
            Err(e) => return Err(format!("{what}: {e}")),
        }
    };
    let (mut out, mut err) = (String::new(), String::new());
    if let Some(mut p) = child.stdout.take() {
        let _ = p.read_to_string(&mut out);
    }
    if let Some(mut p) = child.stderr.take() {
        let _ = p.read_to_string(&mut err);
    }
    if status.success() {
        Ok(out)
    } else {
        Err(format!("{what}: {status}: {}", err.trim()))
    }
}

fn ip_ok(args: &[&str]) {
    if let Err(e) = ip(args) {
        panic!("setting up the network namespaces: {e}");
    }
}

/// Deletes namespaces named `rb<pid>-…` whose process no longer exists
/// (left over by a crashed test run). Once per process.
fn sweep_stale() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| {
        let Ok(list) = ip(&["netns", "list"]) else {
            return;
        };
        for name in list.lines().filter_map(|l| l.split_whitespace().next()) {
            let Some(rest) = name.strip_prefix("rb") else {
                continue;
            };
            let Some((pid, tail)) = rest.split_once('-') else {
                continue;
            };
            let Ok(pid) = pid.parse::<i32>() else {
                continue;
            };
            if pid <= 0 || tail.is_empty() || pid == std::process::id() as i32 {
                continue;
            }
            // SAFETY: signal 0 only checks whether the process exists.
            let gone = unsafe { libc::kill(pid, 0) } == -1
                && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH);
            if gone {
                let _ = ip(&["netns", "del", name]);
            }
        }
    });
}

/// Whether this machine lets the tests make network namespaces (root, and
/// `ip` present): a probe namespace with a veth pair and a bridge can be
/// made, entered and deleted. The reason when not. Probed once per process.
pub fn netns_available() -> Result<(), String> {
    static PROBE: OnceLock<Result<(), String>> = OnceLock::new();
    PROBE
        .get_or_init(|| {
            // SAFETY: geteuid has no preconditions.
            let euid = unsafe { libc::geteuid() };
            let ns = format!("rb{}-probe", std::process::id());
            let _ = ip(&["netns", "del", &ns]);
            ip(&["netns", "add", &ns]).map_err(|e| {
                format!(
                    "needs root to create network namespaces (uid {euid}; ip netns add failed: {e})"
                )
            })?;
            let checks = (|| {
                let ipp = ip_program().to_str().expect("UTF-8");
                ip(&["netns", "exec", &ns, ipp, "link", "set", "lo", "up"])?;
                ip(&[
                    "-n", &ns, "link", "add", "a0", "type", "veth", "peer", "name", "a1",
                ])?;
                ip(&["-n", &ns, "link", "add", "br0", "type", "bridge"])?;
                Ok::<_, String>(())
            })();
            let _ = ip(&["netns", "del", &ns]);
            checks.map_err(|e| format!("network namespaces do not work here: {e}"))?;
            sweep_stale();
            Ok(())
        })
        .clone()
}

/// For a test that needs namespaces: true if they can be used. If not,
/// prints `SKIPPED netns: …` to stderr and returns false — unless
/// `RAILBRIDGE_REQUIRE_NETNS=1`, where it panics (CI runs as root, so a
/// skip there is a failure).
pub fn netns_or_skip(test: &str) -> bool {
    match netns_available() {
        Ok(()) => true,
        Err(why) => {
            if std::env::var("RAILBRIDGE_REQUIRE_NETNS").is_ok_and(|v| v == "1") {
                panic!("netns {test}: RAILBRIDGE_REQUIRE_NETNS=1 but {why}");
            }
            eprintln!("SKIPPED netns: {why} [{test}]");
            false
        }
    }
}

/// One host: its logical name, its namespace and its address.
#[derive(Debug, Clone)]
pub struct Host {
    /// The name the test uses (`orch`, `mass1`, `router`, …).
    pub name: String,
    /// The network namespace.
    pub ns: String,
    /// The host's address (the hub's service address in a hub topology).
    pub addr: Ipv4Addr,
}

/// The namespaces of one test (module docs); everything is undone on drop.
pub struct NetNs {
    hosts: Vec<Host>,
    /// Every namespace made, the hosts' and the switch's.
    namespaces: Vec<String>,
    /// Every process started in the hosts, killed on drop.
    children: Mutex<Vec<Arc<Mutex<Child>>>>,
}

/// The third octet of the next test's subnet.
fn next_subnet() -> u8 {
    static NEXT: AtomicU8 = AtomicU8::new(0);
    1 + NEXT.fetch_add(1, Ordering::Relaxed) % 250
}

impl NetNs {
    fn name(tag: &str, host: &str) -> String {
        format!("rb{}-{tag}-{host}", std::process::id())
    }

    /// Makes (after deleting any leftover of the same name) and registers
    /// one namespace with `lo` up.
    fn add(&mut self, name: &str) {
        let _ = ip(&["netns", "del", name]);
        ip_ok(&["netns", "add", name]);
        self.namespaces.push(name.to_string());
        ip_ok(&["-n", name, "link", "set", "lo", "up"]);
    }

    fn empty() -> Self {
        Self {
            hosts: Vec::new(),
            namespaces: Vec::new(),
            children: Mutex::new(Vec::new()),
        }
    }

    /// Hosts `hosts` on one switched /24, each in its own namespace with its
    /// `eth0` on a port of the bridge of the switch namespace.
    pub fn switched(tag: &str, hosts: &[&str]) -> Self {
        assert!(hosts.len() < 250, "at most 249 hosts");
        let k = next_subnet();
        let mut net = Self::empty();
        let sw = Self::name(tag, "sw");
        net.add(&sw);
        ip_ok(&["-n", &sw, "link", "add", "br0", "type", "bridge"]);
        ip_ok(&["-n", &sw, "link", "set", "br0", "up"]);
        for (i, h) in hosts.iter().enumerate() {
            let ns = Self::name(tag, h);
            net.add(&ns);
            let port = format!("p{i}");
            let addr = Ipv4Addr::new(10, 213, k, i as u8 + 1);
            ip_ok(&[
                "-n", &ns, "link", "add", "eth0", "type", "veth", "peer", "name", &port, "netns",
                &sw,
            ]);
            ip_ok(&["-n", &sw, "link", "set", &port, "master", "br0"]);
            ip_ok(&["-n", &sw, "link", "set", &port, "up"]);
            ip_ok(&[
                "-n",
                &ns,
                "addr",
                "add",
                &format!("{addr}/24"),
                "dev",
                "eth0",
            ]);
            ip_ok(&["-n", &ns, "link", "set", "eth0", "up"]);
            net.hosts.push(Host {
                name: h.to_string(),
                ns,
                addr,
            });
        }
        net
    }

    /// A star: host `hub` and the `spokes`, each spoke on its own /30 link to
    /// the hub and routed to the hub's service address only (module docs).
    pub fn hub(tag: &str, hub: &str, spokes: &[&str]) -> Self {
        assert!(spokes.len() <= 60, "at most 60 spokes");
        let k = next_subnet();
        let mut net = Self::empty();
        let hub_ns = Self::name(tag, hub);
        net.add(&hub_ns);
        let service = Ipv4Addr::new(10, 213, k, 254);
        ip_ok(&[
            "-n",
            &hub_ns,
            "addr",
            "add",
            &format!("{service}/32"),
            "dev",
            "lo",
        ]);
        net.hosts.push(Host {
            name: hub.to_string(),
            ns: hub_ns.clone(),
            addr: service,
        });
        for (i, h) in spokes.iter().enumerate() {
            let ns = Self::name(tag, h);
            net.add(&ns);
            let port = format!("s{i}");
            let near = Ipv4Addr::new(10, 213, k, 4 * i as u8 + 1);
            let addr = Ipv4Addr::new(10, 213, k, 4 * i as u8 + 2);
            ip_ok(&[
                "-n", &ns, "link", "add", "eth0", "type", "veth", "peer", "name", &port, "netns",
                &hub_ns,
            ]);
            ip_ok(&[
                "-n",
                &hub_ns,
                "addr",
                "add",
                &format!("{near}/30"),
                "dev",
                &port,
            ]);
            ip_ok(&["-n", &hub_ns, "link", "set", &port, "up"]);
            ip_ok(&[
                "-n",
                &ns,
                "addr",
                "add",
                &format!("{addr}/30"),
                "dev",
                "eth0",
            ]);
            ip_ok(&["-n", &ns, "link", "set", "eth0", "up"]);
            ip_ok(&[
                "-n",
                &ns,
                "route",
                "add",
                &format!("{service}/32"),
                "via",
                &near.to_string(),
                "dev",
                "eth0",
            ]);
            net.hosts.push(Host {
                name: h.to_string(),
                ns,
                addr,
            });
        }
        net
    }

    /// Host `name`; panics naming the hosts there are.
    pub fn host(&self, name: &str) -> &Host {
        self.hosts
            .iter()
            .find(|h| h.name == name)
            .unwrap_or_else(|| {
                let names: Vec<_> = self.hosts.iter().map(|h| h.name.as_str()).collect();
                panic!("no host `{name}` (hosts: {names:?})")
            })
    }

    /// The namespace of host `name`.
    pub fn ns(&self, name: &str) -> &str {
        &self.host(name).ns
    }

    /// The address of host `name`.
    pub fn addr(&self, name: &str) -> Ipv4Addr {
        self.host(name).addr
    }

    /// Whether host `from` has a route to `to` (`ip route get` in its
    /// namespace).
    pub fn has_route(&self, from: &str, to: Ipv4Addr) -> bool {
        ip(&["-n", self.ns(from), "route", "get", &to.to_string()]).is_ok()
    }

    /// Starts `program args…` in host `host`'s namespace (`ip netns exec`),
    /// stdout and stderr captured; killed at the latest when `self` drops.
    pub fn spawn<S: AsRef<OsStr>>(&self, host: &str, program: &Path, args: &[S]) -> Proc {
        let ns = self.ns(host).to_string();
        let what = format!("{} on {host}", program.display());
        let mut cmd = Command::new(ip_program());
        cmd.args(["netns", "exec", &ns]).arg(program).args(args);
        let p = Proc::start(cmd, what);
        lock(&self.children).push(p.child.clone());
        p
    }

    /// Starts `railbridge run CASE --out OUT EXTRA…` in host `host` (as
    /// [`crate::ExternalRun`] does on this machine); its printed node
    /// commands come from [`Proc::node_commands`].
    pub fn start_run(&self, host: &str, case: &Path, out: &Path, extra: &[&str]) -> Proc {
        let mut args = vec![
            "run".to_string(),
            case.to_str().expect("UTF-8 path").to_string(),
            "--out".to_string(),
            out.to_str().expect("UTF-8 path").to_string(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        self.spawn(host, &crate::railbridge_bin(), &args)
    }

    /// Starts a printed node command (`railbridge node KIND …`, all words)
    /// verbatim in host `host`, the leading `railbridge` replaced by this
    /// build's binary — and, with `connect` given, every `--connect` value
    /// replaced by it.
    pub fn start_node(&self, host: &str, printed: &[String], connect: Option<&str>) -> Proc {
        assert!(
            printed.len() > 2 && printed[0] == "railbridge" && printed[1] == "node",
            "not a printed node command: {printed:?}"
        );
        let mut args: Vec<String> = printed[1..].to_vec();
        if let Some(c) = connect {
            let mut replaced = 0;
            for i in 0..args.len() {
                if args[i] == "--connect" && i + 1 < args.len() {
                    args[i + 1] = c.to_string();
                    replaced += 1;
                } else if args[i].starts_with("--connect=") {
                    args[i] = format!("--connect={c}");
                    replaced += 1;
                }
            }
            assert!(replaced > 0, "no --connect in {printed:?}");
        }
        self.spawn(host, &crate::railbridge_bin(), &args)
    }
}

impl Drop for NetNs {
    fn drop(&mut self) {
        for c in lock(&self.children).drain(..) {
            let mut c = lock(&c);
            let _ = c.kill();
            let _ = c.wait();
        }
        for ns in self.namespaces.drain(..).rev() {
            if let Err(e) = ip(&["netns", "del", &ns]) {
                eprintln!("netns: cannot delete {ns}: {e}");
            }
        }
    }
}

/// The value of `--NAME` in a printed command.
pub fn arg_of<'a>(words: &'a [String], name: &str) -> Option<&'a str> {
    let i = words.iter().position(|w| w == name)?;
    words.get(i + 1).map(String::as_str)
}

/// A process started by the harness: its stdout lines (also kept whole) and
/// its stderr; killed on drop.
pub struct Proc {
    what: String,
    child: Arc<Mutex<Child>>,
    lines: Receiver<String>,
    stdout: Arc<Mutex<String>>,
    stderr: Arc<Mutex<String>>,
    /// Readers of stdout and stderr still running.
    reading: Arc<AtomicUsize>,
    started: Instant,
}

impl Proc {
    /// Starts `cmd` with stdin closed, stdout and stderr captured. On Linux
    /// the child gets SIGKILL if the thread that started it ends, so nothing
    /// outlives a test process that is killed.
    pub fn start(mut cmd: Command, what: String) -> Self {
        cmd.stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        #[cfg(target_os = "linux")]
        {
            use std::os::unix::process::CommandExt;
            // SAFETY: prctl is async-signal-safe; nothing else runs between
            // fork and exec. `ip netns exec` execs the program, which keeps
            // the parent-death signal.
            unsafe {
                cmd.pre_exec(|| {
                    libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                    Ok(())
                });
            }
        }
        let started = Instant::now();
        let mut child = cmd
            .spawn()
            .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
        let (tx, lines) = std::sync::mpsc::channel();
        let stdout = Arc::new(Mutex::new(String::new()));
        let stderr = Arc::new(Mutex::new(String::new()));
        let reading = Arc::new(AtomicUsize::new(2));
        let (out_pipe, err_pipe) = (
            child.stdout.take().expect("piped"),
            child.stderr.take().expect("piped"),
        );
        let (all, r) = (stdout.clone(), reading.clone());
        std::thread::spawn(move || {
            for line in BufReader::new(out_pipe).lines().map_while(Result::ok) {
                let mut a = lock(&all);
                a.push_str(&line);
                a.push('\n');
                drop(a);
                let _ = tx.send(line);
            }
            r.fetch_sub(1, Ordering::SeqCst);
        });
        let (log, r) = (stderr.clone(), reading.clone());
        std::thread::spawn(move || {
            for line in BufReader::new(err_pipe).lines().map_while(Result::ok) {
                let mut l = lock(&log);
                l.push_str(&line);
                l.push('\n');
            }
            r.fetch_sub(1, Ordering::SeqCst);
        });
        Self {
            what,
            child: Arc::new(Mutex::new(child)),
            lines,
            stdout,
            stderr,
            reading,
            started,
        }
    }

    /// The next stdout line starting with `prefix` (earlier lines skipped),
    /// waiting at most `timeout`; panics with the process's output if none
    /// comes (or the process ends first).
    pub fn line_starting(&self, prefix: &str, timeout: Duration) -> String {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) if line.starts_with(prefix) => return line,
                Ok(_) => {}
                Err(RecvTimeoutError::Timeout) => panic!(
                    "{}: no line `{prefix}…` within {timeout:?}; stdout:\n{}\nstderr:\n{}",
                    self.what,
                    self.stdout(),
                    self.stderr()
                ),
                Err(RecvTimeoutError::Disconnected) => panic!(
                    "{}: ended without a line `{prefix}…` ({:?}); stdout:\n{}\nstderr:\n{}",
                    self.what,
                    lock(&self.child).try_wait(),
                    self.stdout(),
                    self.stderr()
                ),
            }
        }
    }

    /// The next `n` node commands the run printed (whole lines starting with
    /// `railbridge node `, split into words), within `timeout` in all.
    pub fn node_commands(&self, n: usize, timeout: Duration) -> Vec<Vec<String>> {
        let deadline = Instant::now() + timeout;
        (0..n)
            .map(|_| {
                let left = deadline.saturating_duration_since(Instant::now());
                self.line_starting("railbridge node ", left)
                    .split_whitespace()
                    .map(String::from)
                    .collect()
            })
            .collect()
    }

    /// What the process wrote to stdout so far.
    pub fn stdout(&self) -> String {
        lock(&self.stdout).clone()
    }

    /// What the process wrote to stderr so far.
    pub fn stderr(&self) -> String {
        lock(&self.stderr).clone()
    }

    /// Waits for the process to end, killing it after `timeout`: its exit
    /// status and the time since it was started. Its output is read to the
    /// end (waiting at most 5 s more for that).
    pub fn wait(&self, timeout: Duration) -> (ExitStatus, Duration) {
        let start = Instant::now();
        let status = loop {
            let mut c = lock(&self.child);
            if let Some(s) = c.try_wait().expect("wait") {
                break s;
            }
            if start.elapsed() > timeout {
                eprintln!("{}: killed after {timeout:?}", self.what);
                let _ = c.kill();
                break c.wait().expect("wait");
            }
            drop(c);
            std::thread::sleep(Duration::from_millis(5));
        };
        let ran = self.started.elapsed();
        let drained = Instant::now();
        while self.reading.load(Ordering::SeqCst) > 0 && drained.elapsed() < Duration::from_secs(5)
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        (status, ran)
    }

    /// Kills the process now (if it still runs) and reaps it.
    pub fn kill(&self) {
        let mut c = lock(&self.child);
        let _ = c.kill();
        let _ = c.wait();
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill();
    }
}
