//! The recorder: everything heard under a key expression (by default `naodrl/**`) goes to an
//! LCM log file, with the zenoh key as the channel name, so that `lcm.EventLog` in Python,
//! `lcm-logplayer` and the other LCM tools read it.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use zenoh::Wait;

use crate::bridge::now_us;
use crate::eventlog::EventLogWriter;
use crate::{LinkError, LinkSession};

struct Sink {
    writer: Option<EventLogWriter<BufWriter<File>>>,
    error: Option<std::io::Error>,
}

fn lock(sink: &Mutex<Sink>) -> MutexGuard<'_, Sink> {
    sink.lock().unwrap_or_else(|p| p.into_inner())
}

/// A running recorder. [`Recorder::finish`] flushes the file.
pub struct Recorder {
    path: PathBuf,
    sink: Arc<Mutex<Sink>>,
    subscriber: Option<zenoh::pubsub::Subscriber<()>>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("events", &self.events())
            .finish()
    }
}

impl Recorder {
    /// Creates (truncates) `path` and records every sample matching `key_expr`.
    pub fn start(session: &LinkSession, path: &Path, key_expr: &str) -> Result<Self, LinkError> {
        let file = File::create(path).map_err(|source| LinkError::Io {
            path: path.to_owned(),
            source,
        })?;
        let sink = Arc::new(Mutex::new(Sink {
            writer: Some(EventLogWriter::new(BufWriter::new(file))),
            error: None,
        }));
        let subscriber = {
            let sink = Arc::clone(&sink);
            session
                .session()
                .declare_subscriber(key_expr.to_owned())
                .callback(move |sample| {
                    let data = sample.payload().to_bytes();
                    let mut s = lock(&sink);
                    let r = match s.writer.as_mut() {
                        Some(w) => w.write_event(now_us(), sample.key_expr().as_str(), &data),
                        None => Ok(()),
                    };
                    if let Err(e) = r {
                        if s.error.is_none() {
                            eprintln!("naodrl-link recorder: write failed: {e}");
                            s.error = Some(e);
                        }
                    }
                })
                .wait()
                .map_err(LinkError::zenoh(format!("declare subscriber {key_expr}")))?
        };
        Ok(Self {
            path: path.to_owned(),
            sink,
            subscriber: Some(subscriber),
        })
    }

    /// Events written so far.
    pub fn events(&self) -> i64 {
        lock(&self.sink).writer.as_ref().map_or(0, |w| w.count())
    }

    /// Stops recording, flushes the file and returns the number of events; the first write
    /// error, if any, is returned instead.
    pub fn finish(mut self) -> Result<i64, LinkError> {
        if let Some(sub) = self.subscriber.take() {
            sub.undeclare()
                .wait()
                .map_err(LinkError::zenoh("undeclare recorder subscriber"))?;
        }
        let mut s = lock(&self.sink);
        let io = |source| LinkError::Io {
            path: self.path.clone(),
            source,
        };
        if let Some(e) = s.error.take() {
            return Err(io(e));
        }
        match s.writer.take() {
            Some(w) => {
                let n = w.count();
                w.finish().map_err(io)?;
                Ok(n)
            }
            None => Ok(0),
        }
    }
}
