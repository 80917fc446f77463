//! Streaming to a viewer (`--spawn`, `--connect`) with every wait bounded.
//!
//! The SDK's gRPC sink blocks the logging thread when its queue is full and, on drop,
//! waits for the last message to be sent without a time limit: a server that accepts
//! the connection and never answers keeps the run from exiting. Here the gRPC sink sits
//! behind a queue of its own, fed by a forwarding thread: a send waits at most
//! [`STALL`] for room (then the viewer counts as stalled and is sent nothing more), a
//! flush waits at most its timeout, and dropping the sink never waits (the forwarding
//! thread and the gRPC client are left to finish, or to end with the process). Before a
//! stream is opened, [`answers_http2`] checks that the server answers the HTTP/2
//! handshake at all.

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use rerun::external::re_uri::RedapUri;
use rerun::log::LogMsg;
use rerun::sink::{GrpcSink, LogSink, SinkFlushError};

/// Longest a log call waits for the viewer to take data before it counts as stalled.
pub const STALL: Duration = Duration::from_secs(10);

/// Longest any flush waits, whatever timeout it is given (the SDK's own background
/// flushes ask for none); after a flush that timed out the viewer counts as stalled.
pub const FLUSH: Duration = Duration::from_secs(20);

/// Messages queued for the viewer at most.
const QUEUE: usize = 4096;

/// Longest the handshake check waits for the server's answer.
const HANDSHAKE: Duration = Duration::from_secs(2);

#[derive(Default)]
struct State {
    queue: VecDeque<LogMsg>,
    /// A message handed to the gRPC sink and not yet taken by it.
    in_flight: bool,
    /// The viewer took nothing for [`STALL`]: everything after is dropped.
    stalled: bool,
    /// The sink was dropped: the forwarder ends once the queue is empty.
    closed: bool,
    /// Messages dropped since the viewer stalled.
    dropped: usize,
}

struct Shared {
    state: Mutex<State>,
    changed: Condvar,
}

impl Shared {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// A gRPC sink whose every wait is bounded (see the module doc).
pub struct BoundedViewerSink {
    shared: Arc<Shared>,
    grpc: Option<Arc<GrpcSink>>,
    /// The flag, for warnings (`--connect URL`).
    what: String,
}

impl BoundedViewerSink {
    /// Stream to the gRPC proxy at `url` (`rerun+http://HOST:PORT/proxy`).
    pub fn new(url: &str, what: &str) -> anyhow::Result<Self> {
        let uri = match url.parse::<RedapUri>() {
            Ok(RedapUri::Proxy(uri)) => uri,
            Ok(_) => anyhow::bail!("{what}: {url} is not a proxy endpoint (…/proxy)"),
            Err(e) => anyhow::bail!("{what}: {e}"),
        };
        let grpc = Arc::new(GrpcSink::new(uri));
        let shared = Arc::new(Shared {
            state: Mutex::new(State::default()),
            changed: Condvar::new(),
        });
        let (s, g) = (shared.clone(), grpc.clone());
        std::thread::Builder::new()
            .name("vsasim-viewer-forward".into())
            .spawn(move || forward(&s, &g))?;
        Ok(Self {
            shared,
            grpc: Some(grpc),
            what: what.to_string(),
        })
    }
}

/// Hand queued messages to the gRPC sink, one at a time (this is where the SDK blocks).
fn forward(s: &Shared, grpc: &GrpcSink) {
    loop {
        let msg = {
            let mut st = s.lock();
            while st.queue.is_empty() && !st.closed {
                st = s.changed.wait(st).unwrap_or_else(|e| e.into_inner());
            }
            let Some(msg) = st.queue.pop_front() else {
                return;
            };
            st.in_flight = true;
            msg
        };
        s.changed.notify_all();
        grpc.send(msg);
        s.lock().in_flight = false;
        s.changed.notify_all();
    }
}

impl LogSink for BoundedViewerSink {
    fn send(&self, msg: LogMsg) {
        let mut st = self.shared.lock();
        if !st.stalled {
            let (g, _) = self
                .shared
                .changed
                .wait_timeout_while(st, STALL, |st| st.queue.len() >= QUEUE)
                .unwrap_or_else(|e| e.into_inner());
            st = g;
            if st.queue.len() >= QUEUE {
                st.stalled = true;
                eprintln!(
                    "warning: {}: the viewer has taken no data for {} s; streaming to it stopped (the run's files are written all the same)",
                    self.what,
                    STALL.as_secs()
                );
            }
        }
        if st.stalled {
            st.dropped += 1;
            return;
        }
        st.queue.push_back(msg);
        drop(st);
        self.shared.changed.notify_all();
    }

    fn default_batcher_config(&self) -> rerun::log::ChunkBatcherConfig {
        // As the SDK's gRPC sink: a live stream.
        rerun::log::ChunkBatcherConfig::LOW_LATENCY
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        let r = self.flush_within(timeout.min(FLUSH));
        if r.is_err() {
            self.shared.lock().stalled = true;
            self.shared.changed.notify_all();
        }
        r
    }
}

impl BoundedViewerSink {
    fn flush_within(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        let deadline = Instant::now() + timeout;
        let left = || deadline.saturating_duration_since(Instant::now());
        {
            let st = self.shared.lock();
            if st.stalled {
                return Err(SinkFlushError::failed(format!(
                    "the viewer stopped taking data; {} messages were not sent",
                    st.dropped + st.queue.len()
                )));
            }
            let (st, _) = self
                .shared
                .changed
                .wait_timeout_while(st, left(), |st| !st.queue.is_empty() || st.in_flight)
                .unwrap_or_else(|e| e.into_inner());
            if !st.queue.is_empty() || st.in_flight {
                return Err(SinkFlushError::Timeout);
            }
        }
        // The SDK's own flush can block before its timeout starts (on a full queue): run
        // it on a thread of its own and wait for it at most the time left.
        let Some(grpc) = self.grpc.clone() else {
            return Ok(());
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let t = left();
        std::thread::Builder::new()
            .name("vsasim-viewer-flush".into())
            .spawn(move || {
                let _ = tx.send(grpc.flush_blocking(t));
            })
            .map_err(|e| SinkFlushError::failed(e.to_string()))?;
        match rx.recv_timeout(left().saturating_add(Duration::from_millis(100))) {
            Ok(r) => r,
            Err(_) => Err(SinkFlushError::Timeout),
        }
    }
}

impl Drop for BoundedViewerSink {
    fn drop(&mut self) {
        self.shared.lock().closed = true;
        self.shared.changed.notify_all();
        // The gRPC client's drop waits, without a limit, for its last message: let a
        // thread of its own do that (it ends with the process if the viewer never answers).
        if let Some(grpc) = self.grpc.take() {
            let _ = std::thread::Builder::new()
                .name("vsasim-viewer-close".into())
                .spawn(move || drop(grpc));
        }
    }
}

/// Does the server at `addr` answer an HTTP/2 connection preface (the start of every
/// gRPC call) within [`HANDSHAKE`]? A server that accepts the connection and sends
/// nothing, or answers with something else, is no viewer.
pub fn answers_http2(addr: &std::net::SocketAddr) -> bool {
    let Ok(mut s) = std::net::TcpStream::connect_timeout(addr, HANDSHAKE) else {
        return false;
    };
    let _ = s.set_read_timeout(Some(HANDSHAKE));
    let _ = s.set_write_timeout(Some(HANDSHAKE));
    // Client preface, then an empty SETTINGS frame (length 0, type 4, flags 0, stream 0).
    let mut hello = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n".to_vec();
    hello.extend_from_slice(&[0, 0, 0, 4, 0, 0, 0, 0, 0]);
    if s.write_all(&hello).is_err() {
        return false;
    }
    // The server's preface is a SETTINGS frame: 9 bytes of frame header, type 4.
    let mut head = [0u8; 9];
    s.read_exact(&mut head).is_ok() && head[3] == 4 && head[4] & 1 == 0
}
