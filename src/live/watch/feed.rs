//! The zenoh side of `reach watch`: the subscription, with the snapshot
//! answers ahead of the stream, and `--format jsonl`.

use std::collections::BTreeMap;
use std::io::Write;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use zenoh::Wait;

use super::WatchOptions;
use crate::live::LiveError;

/// The snapshot query for a subscription: `reach/**` → `reach/**/snapshot`,
/// `reach/x/rgl/0/*` → `reach/x/rgl/0/snapshot`, `reach/x` → `reach/x/**/snapshot`.
pub fn snapshot_selector(keyexpr: &str) -> String {
    let k = keyexpr.trim_end_matches('/');
    if k.ends_with("/**") || k == "**" {
        format!("{k}/snapshot")
    } else if let Some(head) = k.strip_suffix("/*") {
        format!("{head}/snapshot")
    } else {
        format!("{k}/**/snapshot")
    }
}

/// One received message: the key it came on and its payload.
pub type Received = (String, Vec<u8>);

/// A subscription with the snapshot answers first: messages arrive on `rx`.
pub(super) struct Feed {
    session: zenoh::Session,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    pub(super) rx: mpsc::Receiver<Received>,
    /// Where re-queried snapshots go (the same stream).
    again: mpsc::Sender<Received>,
}

impl Feed {
    /// Ask `selector`'s snapshot queryables again, on a thread of its own;
    /// the answers join the stream.
    pub(super) fn requery(&self, selector: String) {
        let (session, tx) = (self.session.clone(), self.again.clone());
        let _ = std::thread::Builder::new().name("reach-requery".into()).spawn(move || {
            for answer in query(&session, &selector) {
                if tx.send(answer).is_err() {
                    break;
                }
            }
        });
    }
}

/// The answers to a snapshot query (none if it fails: the stream goes on).
fn query(session: &zenoh::Session, selector: &str) -> Vec<Received> {
    let Ok(replies) = session.get(selector).timeout(Duration::from_secs(5)).wait() else {
        return Vec::new();
    };
    let mut answers = Vec::new();
    while let Ok(reply) = replies.recv() {
        if let Ok(sample) = reply.result() {
            answers.push((sample.key_expr().to_string(), sample.payload().to_bytes().into_owned()));
        }
    }
    answers
}

pub(super) fn subscribe(options: &WatchOptions) -> Result<Feed, LiveError> {
    let key = crate::live::key_expr(&options.keyexpr)?;
    let session = crate::live::open(&options.zenoh)?;
    let (tx, rx) = mpsc::channel();
    let live = tx.clone();
    // subscribe first, so nothing falls between the snapshot and the stream
    let subscriber = session
        .declare_subscriber(key)
        .callback(move |sample| {
            let _ = live.send((sample.key_expr().to_string(), sample.payload().to_bytes().into_owned()));
        })
        .wait()
        .map_err(|e| LiveError(format!("zenoh: cannot subscribe: {}", crate::live::clean(e))))?;
    // with named endpoints, ask once they are connected (zenoh's open waits
    // only half a second for them)
    if !options.zenoh.connect.is_empty() {
        wait_linked(&session);
    }
    let first = query(&session, &snapshot_selector(&options.keyexpr));
    // answers go ahead of everything the subscriber has queued since
    let (ordered, out) = mpsc::channel();
    for answer in first {
        let _ = ordered.send(answer);
    }
    let again = ordered.clone();
    std::thread::Builder::new()
        .name("reach-watch".into())
        .spawn(move || {
            for m in rx {
                if ordered.send(m).is_err() {
                    break;
                }
            }
        })
        .map_err(|e| LiveError(format!("cannot start the watch thread: {e}")))?;
    drop(tx);
    Ok(Feed {
        session,
        _subscriber: subscriber,
        rx: out,
        again,
    })
}

/// Wait up to 5 s for the session to reach a peer or router.
pub fn wait_linked(session: &zenoh::Session) {
    let until = Instant::now() + Duration::from_secs(5);
    while Instant::now() < until {
        let info = session.info();
        let linked = info.peers_zid().wait().next().is_some() || info.routers_zid().wait().next().is_some();
        if linked {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Print every message as one JSON line, snapshots first. A job whose
/// stream skips a `seq` is asked for its snapshot, which is printed too
/// (at most every 2 s a job); when nothing has come for 2 s and a run seen
/// has not ended, the subscription's snapshots are asked again, so a reader
/// that was away learns what it missed, `run_end` included.
pub fn jsonl(options: &WatchOptions, out: &mut dyn Write) -> Result<(), LiveError> {
    let feed = subscribe(options)?;
    let mut board = super::Dashboard::new(&options.keyexpr);
    let mut asked: BTreeMap<String, Instant> = BTreeMap::new();
    let start = Instant::now();
    let mut printed = 0usize;
    loop {
        if options.count.is_some_and(|n| printed >= n) || (options.until_end && board.all_ended()) {
            return Ok(());
        }
        let wait = match options.timeout {
            Some(t) => match t.checked_sub(start.elapsed()) {
                Some(left) => left.min(IDLE),
                None => return Ok(()),
            },
            None => IDLE,
        };
        match feed.rx.recv_timeout(wait) {
            Ok((key, p)) => {
                board.receive(&key, &p);
                let text = String::from_utf8_lossy(&p);
                if writeln!(out, "{text}").and_then(|()| out.flush()).is_err() {
                    return Ok(()); // the reader went away
                }
                printed += 1;
                for selector in board.wanted() {
                    feed.requery_every(&mut asked, selector);
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if !board.runs.is_empty() && !board.all_ended() {
                    feed.requery_every(&mut asked, snapshot_selector(&options.keyexpr));
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => return Ok(()),
        }
    }
}

/// How long a quiet stream waits before asking the snapshots again.
const IDLE: Duration = Duration::from_secs(2);

impl Feed {
    /// [`Feed::requery`], at most once every [`IDLE`] for one selector.
    pub(super) fn requery_every(&self, asked: &mut BTreeMap<String, Instant>, selector: String) {
        if asked.get(&selector).is_none_or(|t| t.elapsed() >= IDLE) {
            asked.insert(selector.clone(), Instant::now());
            self.requery(selector);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapshot_selectors_follow_the_subscription() {
        assert_eq!(snapshot_selector("reach/**"), "reach/**/snapshot");
        assert_eq!(snapshot_selector("reach/x/rgl/0/*"), "reach/x/rgl/0/snapshot");
        assert_eq!(snapshot_selector("reach/x"), "reach/x/**/snapshot");
    }
}
