//! Order of one peer's messages across its restarts: sessions and sequence numbers.
//!
//! Every sender stamps its messages with a session (boot) id, random and new at each start,
//! and a sequence number that starts again at 1 with each session. A receiver keeps order
//! within the current session only: a message of a new session starts afresh at once, so a
//! restarted sender is never locked out by its old, higher numbers, and the sessions it
//! left are remembered, so that their delayed or reordered stragglers cannot take over
//! again. Both the bridge ([`BridgeCore`](crate::bridge::BridgeCore)) and the robot's gate
//! ([`RobotCommandGate`](crate::gate::RobotCommandGate)) use one [`PeerOrder`].

use std::collections::VecDeque;

/// Sessions a receiver remembers as left (a few restarts' worth of stragglers).
const RETIRED: usize = 16;

/// A fresh session id: random, non-zero, from the operating system's entropy (so two
/// starts within the same microsecond still differ).
pub fn new_session_id() -> i64 {
    loop {
        let id: i64 = rand::random();
        if id != 0 {
            return id;
        }
    }
}

/// How a message stands against what was seen before.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqCheck {
    /// Next in the current session (gaps are loss, and fine).
    Next,
    /// The first of a session: `restart` when it replaces another one.
    NewSession {
        /// Another session was current before this one.
        restart: bool,
    },
    /// Its sequence number was already accepted in this session.
    Duplicate,
    /// A newer sequence number was already accepted in this session.
    OutOfOrder,
    /// Its session is one the sender already left.
    StaleSession,
}

/// The current session of one sender, its last accepted sequence number, and the sessions
/// it left.
#[derive(Debug, Clone, Default)]
pub struct PeerOrder {
    current: Option<(i64, i64)>,
    retired: VecDeque<i64>,
}

impl PeerOrder {
    /// Checks `(session, seq)` and, unless it is to be dropped, records it.
    pub fn check(&mut self, session: i64, seq: i64) -> SeqCheck {
        if self.retired.contains(&session) {
            return SeqCheck::StaleSession;
        }
        match self.current {
            Some((s, last)) if s == session => {
                if seq == last {
                    return SeqCheck::Duplicate;
                }
                if seq < last {
                    return SeqCheck::OutOfOrder;
                }
                self.current = Some((session, seq));
                SeqCheck::Next
            }
            Some((old, _)) => {
                if self.retired.len() == RETIRED {
                    self.retired.pop_front();
                }
                self.retired.push_back(old);
                self.current = Some((session, seq));
                SeqCheck::NewSession { restart: true }
            }
            None => {
                self.current = Some((session, seq));
                SeqCheck::NewSession { restart: false }
            }
        }
    }

    /// Forgets the current session's sequence number without retiring the session: for the
    /// sender's liveliness token coming back, after which the next message starts afresh
    /// whatever its numbers (a sender that reuses its session id, or sends 0, is let in).
    /// Returns whether a session was current.
    pub fn forget(&mut self) -> bool {
        self.current.take().is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_is_kept_within_a_session_and_a_new_session_starts_afresh() {
        let mut o = PeerOrder::default();
        assert_eq!(o.check(7, 1), SeqCheck::NewSession { restart: false });
        assert_eq!(o.check(7, 3), SeqCheck::Next);
        assert_eq!(o.check(7, 3), SeqCheck::Duplicate);
        assert_eq!(o.check(7, 2), SeqCheck::OutOfOrder);
        // A restart: numbers start again at 1 and are let in at once.
        assert_eq!(o.check(9, 1), SeqCheck::NewSession { restart: true });
        assert_eq!(o.check(9, 2), SeqCheck::Next);
        // The old session's stragglers cannot take over again.
        assert_eq!(o.check(7, 4), SeqCheck::StaleSession);
        assert_eq!(o.check(9, 3), SeqCheck::Next);
    }

    #[test]
    fn forgetting_lets_a_sender_without_session_ids_restart() {
        let mut o = PeerOrder::default();
        assert!(!o.forget());
        assert_eq!(o.check(0, 1), SeqCheck::NewSession { restart: false });
        assert_eq!(o.check(0, 50), SeqCheck::Next);
        assert_eq!(o.check(0, 1), SeqCheck::OutOfOrder);
        // Its liveliness token came back: the same session id, seq 1, is let in.
        assert!(o.forget());
        assert_eq!(o.check(0, 1), SeqCheck::NewSession { restart: false });
        assert_eq!(o.check(0, 2), SeqCheck::Next);
    }

    #[test]
    fn session_ids_are_fresh_and_non_zero() {
        let ids: std::collections::BTreeSet<i64> = (0..1000).map(|_| new_session_id()).collect();
        assert_eq!(ids.len(), 1000);
        assert!(!ids.contains(&0));
    }
}
