//! A delaying TCP relay for the network-namespace tests: it accepts
//! connections on `--listen`, opens one connection to `--to` for each, and
//! forwards the bytes both ways, every chunk written `--delay-ms` after it
//! was read. Each direction is a queue of timestamped chunks, delivered in
//! order: a real one-way latency of D on each way (a round trip through the
//! relay costs 2 D), not a throttle — reading goes on while earlier chunks
//! wait for their time.
//!
//! Usage: `delay-relay --listen ADDR:PORT --to ADDR:PORT --delay-ms D`
//!
//! Prints `listening on ADDR:PORT` on stdout once bound (with port 0, the
//! port the OS picked). It keeps no state worth saving: SIGTERM, SIGINT or
//! SIGKILL end it at once, with every socket closed by the kernel.

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A chunk read at some time, due at `due`; `None`: the reading side ended.
type Chunk = (Instant, Option<Vec<u8>>);

fn usage(msg: &str) -> ! {
    eprintln!(
        "delay-relay: {msg}\nusage: delay-relay --listen ADDR:PORT --to ADDR:PORT --delay-ms D"
    );
    std::process::exit(2);
}

fn value(args: &[String], name: &str) -> String {
    let i = args
        .iter()
        .position(|a| a == name)
        .unwrap_or_else(|| usage(&format!("missing {name}")));
    args.get(i + 1)
        .cloned()
        .unwrap_or_else(|| usage(&format!("missing the value of {name}")))
}

fn address(text: &str, name: &str) -> SocketAddr {
    text.to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .unwrap_or_else(|| usage(&format!("{name} {text}: not an ADDR:PORT")))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(a) = args
        .iter()
        .step_by(2)
        .find(|a| !["--listen", "--to", "--delay-ms"].contains(&a.as_str()))
    {
        usage(&format!("unknown argument {a}"));
    }
    let listen = address(&value(&args, "--listen"), "--listen");
    let to = address(&value(&args, "--to"), "--to");
    let delay_ms: f64 = value(&args, "--delay-ms")
        .parse()
        .ok()
        .filter(|d: &f64| d.is_finite() && (0.0..=60_000.0).contains(d))
        .unwrap_or_else(|| usage("--delay-ms: a number of milliseconds in [0, 60000]"));
    let delay = Duration::from_secs_f64(delay_ms / 1000.0);
    let listener = TcpListener::bind(listen).unwrap_or_else(|e| {
        eprintln!("delay-relay: cannot listen on {listen}: {e}");
        std::process::exit(1)
    });
    let bound = listener.local_addr().expect("a bound address");
    println!("listening on {bound}");
    let _ = std::io::stdout().flush();
    for conn in listener.incoming() {
        match conn {
            Ok(client) => {
                std::thread::spawn(move || relay(client, to, delay));
            }
            Err(e) => eprintln!("delay-relay: accept: {e}"),
        }
    }
}

/// Relays one accepted connection to a fresh connection to `to`.
fn relay(client: TcpStream, to: SocketAddr, delay: Duration) {
    let server = match TcpStream::connect(to) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("delay-relay: cannot connect to {to}: {e}");
            let _ = client.shutdown(Shutdown::Both);
            return;
        }
    };
    // Small messages must not wait for Nagle's algorithm: the only latency
    // is the one we add.
    let _ = client.set_nodelay(true);
    let _ = server.set_nodelay(true);
    if let Ok(peer) = client.peer_addr() {
        eprintln!("delay-relay: relaying {peer} to {to}");
    }
    let (Ok(c2), Ok(s2)) = (client.try_clone(), server.try_clone()) else {
        eprintln!("delay-relay: cannot clone a socket");
        return;
    };
    direction(client, s2, delay);
    direction(server, c2, delay);
}

/// Forwards `from` to `to`, each chunk `delay` after it was read, in order.
fn direction(mut from: TcpStream, mut to: TcpStream, delay: Duration) {
    let (tx, rx) = mpsc::channel::<Chunk>();
    let Ok(from_again) = from.try_clone() else {
        return;
    };
    std::thread::spawn(move || {
        let mut buf = vec![0u8; 64 * 1024];
        loop {
            match from.read(&mut buf) {
                Ok(0) | Err(_) => {
                    let _ = tx.send((Instant::now() + delay, None));
                    return;
                }
                Ok(n) => {
                    if tx
                        .send((Instant::now() + delay, Some(buf[..n].to_vec())))
                        .is_err()
                    {
                        return;
                    }
                }
            }
        }
    });
    std::thread::spawn(move || {
        while let Ok((due, chunk)) = rx.recv() {
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
            match chunk {
                Some(bytes) => {
                    if to.write_all(&bytes).is_err() {
                        // The far side is gone: end both ways.
                        let _ = to.shutdown(Shutdown::Both);
                        let _ = from_again.shutdown(Shutdown::Both);
                        return;
                    }
                }
                None => break,
            }
        }
        // The reading side ended: pass the end of stream on.
        let _ = to.shutdown(Shutdown::Write);
    });
}
