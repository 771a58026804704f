//! A TCP delay line: a forwarder that holds every chunk it reads for a fixed time before writing it on,
//! in both directions, order preserved — the fixed delay of a long or slow network path, for machines
//! whose kernel has no netem (`tc qdisc add … netem` answers "Specified qdisc kind is unknown" when the
//! kernel is built without CONFIG_NET_SCH_NETEM). Unlike netem it delays the byte stream, not packets:
//! segments the kernel loses and retransmits (see [`crate::netns`]) are delayed once more by the
//! retransmission, not by this line.

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Forwards every connection made to [`DelayLine::addr`] to its target, each direction `delay` late.
/// Dropping it closes the listener and every connection.
pub struct DelayLine {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    streams: Arc<Mutex<Vec<TcpStream>>>,
    accept: Option<JoinHandle<()>>,
}

impl DelayLine {
    /// Listen on `listen` (port 0: any free one) and forward to `target` with `delay` each way.
    pub fn start(listen: SocketAddr, target: SocketAddr, delay: Duration) -> std::io::Result<Self> {
        let listener = TcpListener::bind(listen)?;
        let addr = listener.local_addr()?;
        // Non-blocking so that the accepting thread sees `stop` within one poll interval.
        listener.set_nonblocking(true)?;
        let stop = Arc::new(AtomicBool::new(false));
        let streams: Arc<Mutex<Vec<TcpStream>>> = Arc::default();
        let (stop2, streams2) = (stop.clone(), streams.clone());
        let accept = std::thread::Builder::new().name("delay-line".into()).spawn(move || {
            while !stop2.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((client, _)) => {
                        if let Err(e) = connect(client, target, delay, &streams2) {
                            eprintln!("delay line {addr} → {target}: {e}");
                        }
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                        std::thread::sleep(Duration::from_millis(2));
                    }
                    Err(e) => {
                        eprintln!("delay line {addr}: accept: {e}");
                        return;
                    }
                }
            }
        })?;
        Ok(Self { addr, stop, streams, accept: Some(accept) })
    }

    /// Where to connect.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The zenoh endpoint of [`DelayLine::addr`]: `tcp/IP:PORT`.
    pub fn endpoint(&self) -> String {
        format!("tcp/{}", self.addr)
    }
}

/// Open the connection to `target` for `client` and start both directions.
fn connect(
    client: TcpStream,
    target: SocketAddr,
    delay: Duration,
    streams: &Mutex<Vec<TcpStream>>,
) -> std::io::Result<()> {
    client.set_nonblocking(false)?;
    let server = TcpStream::connect(target)?;
    // Chunks go out as they fall due: Nagle's algorithm would add its own, variable, delay.
    client.set_nodelay(true)?;
    server.set_nodelay(true)?;
    {
        let mut all = streams.lock().expect("not poisoned");
        all.push(client.try_clone()?);
        all.push(server.try_clone()?);
    }
    pump(client.try_clone()?, server.try_clone()?, delay)?;
    pump(server, client, delay)?;
    Ok(())
}

/// One direction: a reader stamps each chunk with the time it falls due, a writer sends it then.
fn pump(mut from: TcpStream, mut to: TcpStream, delay: Duration) -> std::io::Result<()> {
    let (tx, rx) = mpsc::channel::<(Instant, Vec<u8>)>();
    std::thread::Builder::new().name("delay-read".into()).spawn(move || {
        let mut buf = vec![0u8; 64 * 1024];
        loop {
            match from.read(&mut buf) {
                Ok(0) | Err(_) => return,
                Ok(n) => {
                    if tx.send((Instant::now() + delay, buf[..n].to_vec())).is_err() {
                        return;
                    }
                }
            }
        }
    })?;
    std::thread::Builder::new().name("delay-write".into()).spawn(move || {
        // The channel ends when the reader does (end of stream or error): pass the end on.
        for (due, chunk) in rx {
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
            if to.write_all(&chunk).is_err() {
                break;
            }
        }
        let _ = to.shutdown(Shutdown::Write);
    })?;
    Ok(())
}

impl Drop for DelayLine {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
        for s in self.streams.lock().expect("not poisoned").iter() {
            let _ = s.shutdown(Shutdown::Both);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bytes through the line to an echo server and back arrive unchanged, in order, after at least
    /// twice the delay.
    #[test]
    fn the_line_delays_both_directions_and_keeps_the_bytes() {
        let echo = TcpListener::bind("127.0.0.1:0").unwrap();
        let target = echo.local_addr().unwrap();
        std::thread::spawn(move || {
            let (mut s, _) = echo.accept().unwrap();
            let mut buf = [0u8; 4096];
            loop {
                match s.read(&mut buf) {
                    Ok(0) | Err(_) => return,
                    Ok(n) => s.write_all(&buf[..n]).unwrap(),
                }
            }
        });
        let delay = Duration::from_millis(20);
        let line = DelayLine::start("127.0.0.1:0".parse().unwrap(), target, delay).unwrap();
        let mut c = TcpStream::connect(line.addr()).unwrap();
        c.set_nodelay(true).unwrap();
        let mut round_trips = Vec::new();
        for k in 0..20u32 {
            let sent: Vec<u8> = (0..100 + k * 37).map(|i| (i * 7 + k) as u8).collect();
            let t = Instant::now();
            c.write_all(&sent).unwrap();
            let mut back = vec![0u8; sent.len()];
            c.read_exact(&mut back).unwrap();
            round_trips.push(t.elapsed());
            assert_eq!(back, sent, "message {k}");
        }
        let fastest = round_trips.iter().min().unwrap();
        assert!(*fastest >= 2 * delay, "a round trip took {fastest:?}, under twice {delay:?}");
        drop(line);
        // The line closed the connection: the client reads the end of the stream.
        let mut rest = Vec::new();
        c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        assert_eq!(c.read_to_end(&mut rest).unwrap(), 0);
    }
}
