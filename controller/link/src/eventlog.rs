//! LCM log files (the EventLog format of `lcm-logger` and `lcm.EventLog`).
//!
//! A log is a plain sequence of events, no file header. Each event is, big-endian:
//! sync word `0xEDA1DA01` (u32), event number (i64, from 0), timestamp (i64, us since the Unix
//! epoch), channel length (i32), data length (i32), the channel bytes, the data bytes.

use std::io::Write;

use crate::LinkError;

/// The word that starts every event.
pub const SYNC_WORD: u32 = 0xEDA1_DA01;

/// Longest channel name accepted, bytes.
pub const MAX_CHANNEL_LEN: usize = 1024;

/// Largest event payload accepted, bytes.
pub const MAX_DATA_LEN: usize = 1 << 28;

/// One logged event.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Event {
    /// Event number, from 0.
    pub number: i64,
    /// Reception time, us since the Unix epoch.
    pub timestamp_us: i64,
    /// The channel (here the zenoh key).
    pub channel: String,
    /// The payload.
    pub data: Vec<u8>,
}

/// Writes events to any `Write`.
#[derive(Debug)]
pub struct EventLogWriter<W: Write> {
    out: W,
    next: i64,
}

impl<W: Write> EventLogWriter<W> {
    /// A writer whose first event is number 0.
    pub fn new(out: W) -> Self {
        Self { out, next: 0 }
    }

    /// Events written so far.
    pub fn count(&self) -> i64 {
        self.next
    }

    /// Appends one event; channel and data longer than the limits are refused.
    pub fn write_event(
        &mut self,
        timestamp_us: i64,
        channel: &str,
        data: &[u8],
    ) -> std::io::Result<()> {
        if channel.len() > MAX_CHANNEL_LEN || data.len() > MAX_DATA_LEN {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "channel or data too long for an LCM log event",
            ));
        }
        let mut head = [0u8; 28];
        head[..4].copy_from_slice(&SYNC_WORD.to_be_bytes());
        head[4..12].copy_from_slice(&self.next.to_be_bytes());
        head[12..20].copy_from_slice(&timestamp_us.to_be_bytes());
        // Both lengths are below the limits checked above, far under i32::MAX.
        head[20..24].copy_from_slice(&(channel.len() as i32).to_be_bytes());
        head[24..28].copy_from_slice(&(data.len() as i32).to_be_bytes());
        self.out.write_all(&head)?;
        self.out.write_all(channel.as_bytes())?;
        self.out.write_all(data)?;
        self.next += 1;
        Ok(())
    }

    /// Flushes and returns the inner writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Parses a whole log. A truncated last event is an error, as is a bad sync word.
pub fn read_events(bytes: &[u8]) -> Result<Vec<Event>, LinkError> {
    let mut events = Vec::new();
    let mut pos = 0;
    let bad = |offset, reason| LinkError::EventLog { offset, reason };
    while pos < bytes.len() {
        let head = bytes
            .get(pos..pos + 28)
            .ok_or(bad(pos, "truncated header"))?;
        let word = |a: usize, b: usize| &head[a..b];
        let u32_at = |a| u32::from_be_bytes(word(a, a + 4).try_into().unwrap_or([0; 4]));
        let i64_at = |a| i64::from_be_bytes(word(a, a + 8).try_into().unwrap_or([0; 8]));
        if u32_at(0) != SYNC_WORD {
            return Err(bad(pos, "bad sync word"));
        }
        let number = i64_at(4);
        let timestamp_us = i64_at(12);
        let clen = u32_at(20) as i32;
        let dlen = u32_at(24) as i32;
        let clen = usize::try_from(clen)
            .ok()
            .filter(|n| *n <= MAX_CHANNEL_LEN)
            .ok_or(bad(pos, "channel length out of bounds"))?;
        let dlen = usize::try_from(dlen)
            .ok()
            .filter(|n| *n <= MAX_DATA_LEN)
            .ok_or(bad(pos, "data length out of bounds"))?;
        let body = bytes
            .get(pos + 28..pos + 28 + clen + dlen)
            .ok_or(bad(pos, "truncated event"))?;
        let channel = std::str::from_utf8(&body[..clen])
            .map_err(|_| bad(pos, "channel is not UTF-8"))?
            .to_owned();
        events.push(Event {
            number,
            timestamp_us,
            channel,
            data: body[clen..].to_vec(),
        });
        pos += 28 + clen + dlen;
    }
    Ok(events)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_have_the_documented_layout_and_parse_back() {
        let mut w = EventLogWriter::new(Vec::new());
        w.write_event(1_000_000, "naodrl/a/state", &[1, 2, 3])
            .unwrap();
        w.write_event(2_000_000, "x", &[]).unwrap();
        let bytes = w.finish().unwrap();
        assert_eq!(&bytes[..4], &[0xED, 0xA1, 0xDA, 0x01]);
        assert_eq!(&bytes[4..12], &0i64.to_be_bytes());
        assert_eq!(&bytes[12..20], &1_000_000i64.to_be_bytes());
        assert_eq!(&bytes[20..24], &14i32.to_be_bytes());
        assert_eq!(&bytes[24..28], &3i32.to_be_bytes());
        assert_eq!(&bytes[28..42], b"naodrl/a/state");
        assert_eq!(bytes.len(), 28 + 14 + 3 + 28 + 1);
        let ev = read_events(&bytes).unwrap();
        assert_eq!(ev.len(), 2);
        assert_eq!(
            (ev[1].number, ev[1].timestamp_us, ev[1].channel.as_str()),
            (1, 2_000_000, "x")
        );
        assert_eq!(ev[0].data, vec![1, 2, 3]);
        for k in 1..bytes.len() {
            if k != 45 {
                assert!(read_events(&bytes[..k]).is_err(), "prefix {k}");
            }
        }
        let mut bad = bytes.clone();
        bad[0] = 0;
        assert!(matches!(
            read_events(&bad),
            Err(LinkError::EventLog { offset: 0, .. })
        ));
    }
}

#[cfg(test)]
mod python_fixture {
    use super::*;
    use crate::{LcmMessage, StepTelemetry, WalkCommand};

    /// A log written by `lcm.EventLog` (lcm 1.5.3, Python) with two events.
    const LOG: &[u8] = include_bytes!("../tests/fixtures/python_eventlog.lcmlog");

    #[test]
    fn reads_a_log_written_by_python_lcm() {
        let ev = read_events(LOG).unwrap();
        assert_eq!(ev.len(), 2);
        assert_eq!((ev[0].number, ev[0].timestamp_us), (0, 1000));
        assert_eq!(ev[0].channel, "naodrl/robot/nao1/cmd/walk");
        assert_eq!(WalkCommand::decode(&ev[0].data).unwrap().ttl_ms, 400);
        assert_eq!((ev[1].number, ev[1].timestamp_us), (1, 2000));
        assert_eq!(StepTelemetry::decode(&ev[1].data).unwrap().step, 99);
        // Our writer reproduces the file byte for byte.
        let mut w = EventLogWriter::new(Vec::new());
        for e in &ev {
            w.write_event(e.timestamp_us, &e.channel, &e.data).unwrap();
        }
        assert_eq!(w.finish().unwrap(), LOG);
    }
}
