//! Presence: each side of a link declares a liveliness token (`naodrl/robot/<robot>/alive/...`,
//! see [`keys`](crate::keys)) and watches the other's, so that it can say when the other
//! comes and goes (a SIGKILLed process's token disappears when its link lease runs out,
//! about 1 s with the loopback default).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use zenoh::sample::SampleKind;
use zenoh::Wait;

use crate::{LinkError, LinkSession};

#[derive(Debug, Default)]
struct Counts {
    appeared: AtomicU64,
    left: AtomicU64,
}

/// A running watch of one liveliness key expression; dropping it stops the watch.
pub struct PresenceWatch {
    counts: Arc<Counts>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
}

impl std::fmt::Debug for PresenceWatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PresenceWatch")
            .field("appeared", &self.appeared())
            .field("left", &self.left())
            .finish()
    }
}

impl PresenceWatch {
    /// Watches the tokens matching `key_expr`, including those already declared, and
    /// writes `"<who>: <token> is up"` / `"<who>: <token> went away"` on stderr.
    pub fn start(session: &LinkSession, key_expr: &str, who: &str) -> Result<Self, LinkError> {
        let counts = Arc::new(Counts::default());
        let c = Arc::clone(&counts);
        let who = who.to_owned();
        let subscriber = session
            .session()
            .liveliness()
            .declare_subscriber(key_expr.to_owned())
            .history(true)
            .callback(move |sample| {
                let (n, what) = match sample.kind() {
                    SampleKind::Put => (&c.appeared, "is up"),
                    SampleKind::Delete => (&c.left, "went away"),
                };
                n.fetch_add(1, Ordering::Relaxed);
                eprintln!("{who}: {} {what}", sample.key_expr());
            })
            .wait()
            .map_err(LinkError::zenoh(format!(
                "declare liveliness subscriber {key_expr}"
            )))?;
        Ok(Self {
            counts,
            _subscriber: subscriber,
        })
    }

    /// Times a matching token appeared.
    pub fn appeared(&self) -> u64 {
        self.counts.appeared.load(Ordering::Relaxed)
    }

    /// Times a matching token went away.
    pub fn left(&self) -> u64 {
        self.counts.left.load(Ordering::Relaxed)
    }
}
