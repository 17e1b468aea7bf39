//! `reach watch --web`: the dashboard as a web page.
//!
//! One HTTP server (axum, on a one-worker tokio runtime) serves the page
//! (`assets/web/`, built into the binary), a WebSocket feed and the
//! snapshot (and `GET /api/stats`, the server's counts). The feed forwards every `reach/v4` message the zenoh
//! subscription receives, as `{"key": KEY, "message": MESSAGE}` text
//! frames; `GET /api/snapshot` asks the runs' snapshot queryables and
//! streams the replies back in the same frames, one a line, so a tab opened mid-run
//! draws everything at once. The page holds its own model of the jobs, as
//! the terminal dashboard does.
//!
//! What the server does between zenoh and the tabs:
//! - every payload is read with [`Message::parse`]; one that is not a
//!   `reach/v4` message is skipped and counted (the page shows the count);
//! - state messages, which the schema lets a reader drop, are forwarded at
//!   most [`STATE_PERIOD`] apart per key: the latest one wins, so a tab
//!   costs the same at `every 1 steps` as at `every 100 steps`; graph,
//!   metric and event messages are all forwarded, in order;
//! - what the server holds is bounded: [`QUEUE`] payloads between zenoh
//!   and the dispatcher (more are dropped and counted, and the page, seeing
//!   a `seq` skipped, asks that job's snapshot), [`FRAMES`] frames per tab
//!   (a tab that falls further behind is told how many it lost, and asks
//!   the snapshots), and one pending state per key.
//!
//! Nothing a tab sends reaches zenoh or a run: the routes are `GET`, the
//! WebSocket's incoming frames are read and dropped, and the snapshot
//! query is a zenoh `get` inside the watched key expression. A loopback
//! server answers only requests whose `Host` is a loopback name and
//! refuses WebSockets opened from other origins, so a web site in the same
//! browser cannot read the run through it.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use axum::extract::ws::{Message as WsMessage, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, Request, State as AxumState};
use axum::http::{header, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use tokio::sync::broadcast;
use zenoh::Wait;

use super::schema::Message;
use super::watch::{snapshot_selector, WatchOptions};
use super::LiveError;
use crate::diag::{codes, Diagnostic};

/// Where `reach watch --web` serves when no address is given.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:8080";
/// The shortest time between two state messages forwarded for one key (the
/// page redraws the world at most every 200 ms: more would be parsed and
/// never drawn).
pub const STATE_PERIOD: Duration = Duration::from_millis(200);
/// Payloads waiting between zenoh's callback and the dispatcher.
pub const QUEUE: usize = 16_384;
/// Frames waiting for one tab.
pub const FRAMES: usize = 1024;
/// How often the tabs are told the server's counts.
const STATS_PERIOD: Duration = Duration::from_secs(1);

/// The page and its assets, built into the binary.
const ASSETS: &[(&str, &str, &str)] = &[
    (
        "/",
        "text/html; charset=utf-8",
        include_str!("../../assets/web/index.html"),
    ),
    (
        "/app.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/web/app.js"),
    ),
    (
        "/world.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/web/world.js"),
    ),
    (
        "/style.css",
        "text/css; charset=utf-8",
        include_str!("../../assets/web/style.css"),
    ),
    (
        "/uplot.iife.min.js",
        "text/javascript; charset=utf-8",
        include_str!("../../assets/web/uplot/uPlot.iife.min.js"),
    ),
    (
        "/uplot.min.css",
        "text/css; charset=utf-8",
        include_str!("../../assets/web/uplot/uPlot.min.css"),
    ),
];

/// The address `--web [ADDR]` names: `HOST:PORT` with an IP address or
/// `localhost`.
pub fn parse_address(text: &str) -> Result<SocketAddr, Diagnostic> {
    if let Ok(a) = text.parse::<SocketAddr>() {
        return Ok(a);
    }
    if let Some(port) = text.strip_prefix("localhost:") {
        if let Ok(port) = port.parse::<u16>() {
            return Ok(SocketAddr::from(([127, 0, 0, 1], port)));
        }
    }
    Err(
        Diagnostic::error(codes::BAD_ARGUMENT, format!("--web {text}: not an address to serve on")).help(format!(
            "write it as HOST:PORT with an IP address, e.g. --web {DEFAULT_ADDRESS}; \
         a key expression goes before --web: reach watch 'reach/**' --web"
        )),
    )
}

/// Take the address: loopback, or any with `public`; in use or refused is
/// [`codes::WEB_ADDRESS`] naming it.
pub fn bind(address: SocketAddr, public: bool) -> Result<std::net::TcpListener, Diagnostic> {
    if !address.ip().is_loopback() && !public {
        return Err(Diagnostic::error(
            codes::WEB_NOT_LOOPBACK,
            format!("--web {address} would serve the dashboard to other machines"),
        )
        .help(format!(
            "add --web-public to mean it (anyone who can reach {address} sees the runs), \
             or serve on loopback: --web 127.0.0.1:{}",
            address.port()
        )));
    }
    std::net::TcpListener::bind(address).map_err(|e| {
        let why = match e.kind() {
            std::io::ErrorKind::AddrInUse => format!("port {} is in use", address.port()),
            std::io::ErrorKind::PermissionDenied => format!("port {} is not allowed to this user", address.port()),
            std::io::ErrorKind::AddrNotAvailable => format!("{} is not an address of this machine", address.ip()),
            _ => e.to_string(),
        };
        Diagnostic::error(
            codes::WEB_ADDRESS,
            format!("the dashboard cannot listen on {address}: {why}"),
        )
        .help(format!(
            "another program (perhaps another `reach watch --web`) may hold it; pick another port, \
             e.g. --web {}:{}, or port 0 for any free one",
            address.ip(),
            address.port().wrapping_add(1).max(1024)
        ))
    })
}

/// What the server counts, shown on the page.
#[derive(Default)]
struct Counts {
    /// Payloads the subscription received.
    received: AtomicU64,
    /// Payloads that were not `reach/v4` messages.
    rejected: AtomicU64,
    /// Payloads dropped because the dispatcher was [`QUEUE`] behind.
    dropped: AtomicU64,
    /// State messages superseded by a newer one within [`STATE_PERIOD`].
    coalesced: AtomicU64,
    tabs: AtomicUsize,
    last_rejection: Mutex<Option<String>>,
}

impl Counts {
    fn reject(&self, why: String) {
        self.rejected.fetch_add(1, Ordering::Relaxed);
        if let Ok(mut last) = self.last_rejection.lock() {
            *last = Some(why);
        }
    }

    fn frame(&self) -> String {
        let last = self.last_rejection.lock().ok().and_then(|l| l.clone());
        serde_json::json!({
            "stats": {
                "received": self.received.load(Ordering::Relaxed),
                "rejected": self.rejected.load(Ordering::Relaxed),
                "dropped": self.dropped.load(Ordering::Relaxed),
                "coalesced": self.coalesced.load(Ordering::Relaxed),
                "tabs": self.tabs.load(Ordering::Relaxed),
                "last_rejection": last,
            }
        })
        .to_string()
    }
}

/// A payload as a frame for the page, if it is a `reach/v4` message.
fn frame(key: &str, payload: &[u8], counts: &Counts) -> Option<(Message, String)> {
    let message = match Message::parse(payload) {
        Ok(m) => m,
        Err(e) => {
            counts.reject(format!("{key}: {e}"));
            return None;
        }
    };
    // parse read it as JSON, so it is UTF-8
    let text = std::str::from_utf8(payload).ok()?;
    let key = serde_json::to_string(key).ok()?;
    Some((message, format!("{{\"key\":{key},\"message\":{text}}}")))
}

/// What the handlers share.
struct Hub {
    session: zenoh::Session,
    keyexpr: String,
    frames: broadcast::Sender<Utf8Bytes>,
    counts: Arc<Counts>,
    /// Only loopback `Host`s and same-origin WebSockets are served.
    loopback: bool,
    port: u16,
}

/// Serve the dashboard on `listener` (from [`bind`]) until `options.timeout`,
/// or for ever. `ready` hears the address once the page can be opened.
pub fn serve(
    listener: std::net::TcpListener,
    options: &WatchOptions,
    ready: impl FnOnce(SocketAddr),
) -> Result<(), LiveError> {
    let address = listener
        .local_addr()
        .map_err(|e| LiveError(format!("the dashboard's socket: {e}")))?;
    let key = crate::live::key_expr(&options.keyexpr)?;
    let session = crate::live::open(&options.zenoh)?;
    let counts = Arc::new(Counts::default());
    let (tx, rx) = mpsc::sync_channel::<(String, Vec<u8>)>(QUEUE);
    let callback_counts = counts.clone();
    let subscriber = session
        .declare_subscriber(key)
        .callback(move |sample| {
            callback_counts.received.fetch_add(1, Ordering::Relaxed);
            let item = (sample.key_expr().to_string(), sample.payload().to_bytes().into_owned());
            if tx.try_send(item).is_err() {
                callback_counts.dropped.fetch_add(1, Ordering::Relaxed);
            }
        })
        .wait()
        .map_err(|e| LiveError(format!("zenoh: cannot subscribe: {}", crate::live::clean(e))))?;
    if !options.zenoh.connect.is_empty() {
        super::watch::wait_linked(&session);
    }
    let (frames, _) = broadcast::channel(FRAMES);
    let hub = Arc::new(Hub {
        session,
        keyexpr: options.keyexpr.clone(),
        frames: frames.clone(),
        counts: counts.clone(),
        loopback: address.ip().is_loopback(),
        port: address.port(),
    });
    std::thread::Builder::new()
        .name("reach-web".into())
        .spawn(move || dispatch(rx, &frames, &counts))
        .map_err(|e| LiveError(format!("cannot start the dashboard's thread: {e}")))?;

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .thread_name("reach-web-http")
        .enable_all()
        .build()
        .map_err(|e| LiveError(format!("cannot start the dashboard's server: {e}")))?;
    let timeout = options.timeout;
    let served = runtime.block_on(async move {
        listener
            .set_nonblocking(true)
            .map_err(|e| LiveError(format!("the dashboard's socket: {e}")))?;
        let listener = tokio::net::TcpListener::from_std(listener)
            .map_err(|e| LiveError(format!("the dashboard's socket: {e}")))?;
        let app = router(hub);
        ready(address);
        let server = axum::serve(listener, app);
        match timeout {
            Some(t) => {
                tokio::select! {
                    r = server => r,
                    () = tokio::time::sleep(t) => Ok(()),
                }
            }
            None => server.await,
        }
        .map_err(|e| LiveError(format!("the dashboard's server: {e}")))
    });
    runtime.shutdown_timeout(Duration::from_secs(1));
    drop(subscriber);
    served
}

fn router(hub: Arc<Hub>) -> Router {
    let mut app = Router::new()
        .route("/api/feed", get(feed))
        .route("/api/snapshot", get(snapshot))
        .route("/api/stats", get(stats));
    for &(path, content_type, body) in ASSETS {
        app = app.route(path, get(move || async move { asset(content_type, body) }));
    }
    app.layer(axum::middleware::from_fn_with_state(hub.clone(), guard))
        .with_state(hub)
}

fn asset(content_type: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-store"),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
            (
                header::CONTENT_SECURITY_POLICY,
                "default-src 'self'; connect-src 'self'; img-src 'self' data:; style-src 'self'",
            ),
        ],
        body,
    )
        .into_response()
}

/// A loopback server answers only loopback `Host`s (no DNS rebinding), and
/// any server only same-origin WebSockets.
async fn guard(AxumState(hub): AxumState<Arc<Hub>>, request: Request, next: Next) -> Response {
    let headers = request.headers();
    let host = headers.get(header::HOST).and_then(|h| h.to_str().ok()).unwrap_or("");
    if hub.loopback && !loopback_host(host, hub.port) {
        return (
            StatusCode::FORBIDDEN,
            "this dashboard answers loopback addresses only\n",
        )
            .into_response();
    }
    if let Some(origin) = headers.get(header::ORIGIN) {
        let same = origin
            .to_str()
            .ok()
            .and_then(|o| o.strip_prefix("http://"))
            .is_some_and(|o| o.eq_ignore_ascii_case(host));
        if !same {
            return (
                StatusCode::FORBIDDEN,
                "another site's page may not read this dashboard\n",
            )
                .into_response();
        }
    }
    next.run(request).await
}

fn loopback_host(host: &str, port: u16) -> bool {
    let Some((name, p)) = host.rsplit_once(':') else {
        return false;
    };
    if p.parse::<u16>().ok() != Some(port) {
        return false;
    }
    let name = name.trim_start_matches('[').trim_end_matches(']');
    name.eq_ignore_ascii_case("localhost") || name.parse::<std::net::IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// From zenoh's callback to the tabs: read, count, thin the states, forward.
fn dispatch(rx: mpsc::Receiver<(String, Vec<u8>)>, frames: &broadcast::Sender<Utf8Bytes>, counts: &Counts) {
    // per key: the state waiting to go, and when the last one went
    let mut pending: BTreeMap<String, String> = BTreeMap::new();
    let mut sent: BTreeMap<String, Instant> = BTreeMap::new();
    let mut last_stats = Instant::now();
    loop {
        let wait = STATE_PERIOD.min(STATS_PERIOD.saturating_sub(last_stats.elapsed()));
        match rx.recv_timeout(wait) {
            Ok((key, payload)) => {
                let Some((message, text)) = frame(&key, &payload, counts) else {
                    continue;
                };
                if matches!(message, Message::State(_)) {
                    if sent.get(&key).is_some_and(|t| t.elapsed() < STATE_PERIOD) {
                        if pending.insert(key, text).is_some() {
                            counts.coalesced.fetch_add(1, Ordering::Relaxed);
                        }
                        continue;
                    }
                    pending.remove(&key);
                    sent.insert(key, Instant::now());
                }
                // no tab open is not a fault
                let _ = frames.send(text.into());
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => return,
        }
        let due: Vec<String> = pending
            .keys()
            .filter(|k| sent.get(*k).is_none_or(|t| t.elapsed() >= STATE_PERIOD))
            .cloned()
            .collect();
        for key in due {
            if let Some(text) = pending.remove(&key) {
                sent.insert(key, Instant::now());
                let _ = frames.send(text.into());
            }
        }
        if last_stats.elapsed() >= STATS_PERIOD {
            last_stats = Instant::now();
            let _ = frames.send(counts.frame().into());
        }
    }
}

/// The WebSocket: a hello, then every frame. What the tab sends is read and dropped.
async fn feed(AxumState(hub): AxumState<Arc<Hub>>, upgrade: WebSocketUpgrade) -> Response {
    upgrade.on_upgrade(move |socket| forward(hub, socket))
}

async fn forward(hub: Arc<Hub>, mut socket: WebSocket) {
    let mut frames = hub.frames.subscribe();
    hub.counts.tabs.fetch_add(1, Ordering::Relaxed);
    let hello = serde_json::json!({
        "hello": { "keyexpr": hub.keyexpr, "schema": super::schema::SCHEMA, "state_period_ms": STATE_PERIOD.as_millis() as u64 }
    })
    .to_string();
    let mut open = socket.send(WsMessage::Text(hello.into())).await.is_ok()
        && socket.send(WsMessage::Text(hub.counts.frame().into())).await.is_ok();
    while open {
        tokio::select! {
            frame = frames.recv() => {
                let text: Utf8Bytes = match frame {
                    Ok(t) => t,
                    Err(broadcast::error::RecvError::Lagged(n)) => format!("{{\"lagged\":{n}}}").into(),
                    Err(broadcast::error::RecvError::Closed) => break,
                };
                open = socket.send(WsMessage::Text(text)).await.is_ok();
            }
            incoming = socket.recv() => {
                // a tab writes nothing anywhere: its frames are dropped
                open = matches!(incoming, Some(Ok(m)) if !matches!(m, WsMessage::Close(_)));
            }
        }
    }
    hub.counts.tabs.fetch_sub(1, Ordering::Relaxed);
}

/// `GET /api/stats`: the server's counts, as the tabs hear them every second.
async fn stats(AxumState(hub): AxumState<Arc<Hub>>) -> Response {
    (
        [
            (header::CONTENT_TYPE, "application/json"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        hub.counts.frame(),
    )
        .into_response()
}

#[derive(serde::Deserialize)]
struct SnapshotQuery {
    /// One job: `PREFIX/AGENT/SEED`; without it, every job of the watched key expression.
    job: Option<String>,
}

/// `GET /api/snapshot[?job=PREFIX/AGENT/SEED]`: the snapshot replies as
/// they come, one frame a line (zenoh's `get` ends when every queryable
/// has answered, or after 5 s; the page draws each answer at once).
async fn snapshot(AxumState(hub): AxumState<Arc<Hub>>, Query(q): Query<SnapshotQuery>) -> Response {
    let selector = match &q.job {
        None => snapshot_selector(&hub.keyexpr),
        Some(job) => match job_selector(job, &hub.keyexpr) {
            Ok(s) => s,
            Err(why) => return (StatusCode::BAD_REQUEST, format!("{why}\n")).into_response(),
        },
    };
    let (tx, rx) = tokio::sync::mpsc::channel::<Result<String, std::convert::Infallible>>(16);
    let answers = hub.clone();
    tokio::spawn(async move {
        let Ok(replies) = answers
            .session
            .get(&selector)
            // each reply as it comes, not all at the end
            .consolidation(zenoh::query::ConsolidationMode::None)
            .timeout(Duration::from_secs(5))
            .await
        else {
            return;
        };
        while let Ok(reply) = replies.recv_async().await {
            let Ok(sample) = reply.result() else { continue };
            let payload = sample.payload().to_bytes();
            if let Some((_, mut text)) = frame(sample.key_expr().as_str(), &payload, &answers.counts) {
                text.push('\n');
                if tx.send(Ok(text)).await.is_err() {
                    return; // the tab went away
                }
            }
        }
    });
    let body = axum::body::Body::from_stream(tokio_stream(rx));
    (
        [
            (header::CONTENT_TYPE, "application/x-ndjson"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        body,
    )
        .into_response()
}

/// A receiver as a stream, for a streamed body.
fn tokio_stream<T: Send + 'static>(
    mut rx: tokio::sync::mpsc::Receiver<T>,
) -> impl futures_util::Stream<Item = T> + Send + 'static {
    futures_util::stream::poll_fn(move |cx| rx.poll_recv(cx))
}

/// One job's snapshot key, if `job` names one place inside the watched key expression.
fn job_selector(job: &str, keyexpr: &str) -> Result<String, String> {
    if job.contains(['*', '$', '?', '#']) {
        return Err(format!("`{job}` is not one job: it holds a wildcard"));
    }
    let selector = format!("{job}/snapshot");
    let key = zenoh::key_expr::KeyExpr::try_from(selector.clone())
        .map_err(|e| format!("`{job}` is not a job's key: {}", crate::live::clean(e)))?;
    let watched = zenoh::key_expr::KeyExpr::try_from(snapshot_selector(keyexpr))
        .map_err(|e| format!("the watched key expression: {}", crate::live::clean(e)))?;
    if !watched.intersects(&key) {
        return Err(format!("`{job}` is not watched here (`{keyexpr}`)"));
    }
    Ok(selector)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_hosts_of_the_port_are_served() {
        for host in [
            "127.0.0.1:8080",
            "localhost:8080",
            "LOCALHOST:8080",
            "[::1]:8080",
            "127.1.2.3:8080",
        ] {
            assert!(loopback_host(host, 8080), "{host}");
        }
        for host in [
            "evil.example:8080",
            "127.0.0.1:8081",
            "127.0.0.1",
            "",
            "10.0.0.1:8080",
            "localhost.evil:8080",
        ] {
            assert!(!loopback_host(host, 8080), "{host}");
        }
    }

    #[test]
    fn a_job_query_stays_inside_the_watched_keys() {
        assert_eq!(
            job_selector("reach/q/rgl/0", "reach/**"),
            Ok("reach/q/rgl/0/snapshot".to_string())
        );
        assert!(job_selector("other/q/rgl/0", "reach/**")
            .unwrap_err()
            .contains("not watched"));
        assert!(job_selector("reach/**", "reach/**").unwrap_err().contains("wildcard"));
        assert!(job_selector("reach//x", "reach/**").is_err());
    }

    #[test]
    fn foreign_payloads_are_counted_not_forwarded() {
        let counts = Counts::default();
        let bad: [&[u8]; 3] = [
            b"not json",
            br#"{"schema":"reach/v1","kind":"state"}"#,
            br#"{"schema":"reach/v4","kind":"nope"}"#,
        ];
        for bad in bad {
            assert!(frame("reach/x/rgl/0/state", bad, &counts).is_none());
        }
        assert_eq!(counts.rejected.load(Ordering::Relaxed), 3);
        let last = counts.last_rejection.lock().unwrap().clone().unwrap();
        assert!(last.starts_with("reach/x/rgl/0/state: unknown kind `nope`"), "{last}");
        let event = br#"{"schema":"reach/v4","kind":"event","experiment":"e","event":"run_end","agent":null,"seed":null,"step":null,"phase":null,"budget":null,"error":null,"run":null,"seq":1}"#;
        let (_, text) = frame("reach/x/run/events", event, &counts).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["key"], "reach/x/run/events");
        assert_eq!(v["message"]["event"], "run_end");
        assert_eq!(counts.rejected.load(Ordering::Relaxed), 3);
    }

    #[test]
    fn addresses_are_parsed_and_only_loopback_is_served_without_the_flag() {
        assert_eq!(
            parse_address("localhost:9000").unwrap(),
            SocketAddr::from(([127, 0, 0, 1], 9000))
        );
        assert_eq!(parse_address("[::1]:9000").unwrap().port(), 9000);
        let bad = parse_address("reach/**").unwrap_err();
        assert_eq!(bad.code, codes::BAD_ARGUMENT);
        let public = bind("0.0.0.0:0".parse().unwrap(), false).unwrap_err();
        assert_eq!(public.code, codes::WEB_NOT_LOOPBACK);
        let held = bind("127.0.0.1:0".parse().unwrap(), false).unwrap();
        let port = held.local_addr().unwrap().port();
        let taken = bind(SocketAddr::from(([127, 0, 0, 1], port)), false).unwrap_err();
        assert_eq!(taken.code, codes::WEB_ADDRESS);
        assert!(
            taken.message.contains(&format!("port {port} is in use")),
            "{}",
            taken.message
        );
    }
}
