//! WIP
#![deny(missing_docs)]
pub mod bridge;
mod error;
pub mod keys;
pub mod lcm;
pub mod messages;
pub mod session;
pub mod twist;
pub use error::LinkError;
pub use lcm::{LcmError, LcmMessage};
pub use messages::{EpisodeSummary, RobotState, StepTelemetry, WalkCommand};
pub use session::{LinkSession, SessionConfig, SessionRole};

#[cfg(test)]
mod topo_tests {
    use super::*;
    use zenoh::Wait;
    use std::sync::mpsc;
    use std::time::Duration;

    #[test]
    fn three_processes_meet() {
        let cfg = SessionConfig::loopback(27447);
        let a = LinkSession::open(&cfg).unwrap();
        let b = LinkSession::open(&cfg).unwrap();
        let c = LinkSession::open(&cfg).unwrap();
        eprintln!("{:?} {:?} {:?}", a, b, c);
        let (tx, rx) = mpsc::channel();
        let tx2 = tx.clone();
        let _s = c.session().declare_subscriber("naodrl/**").callback(move |s| { tx.send(format!("c {}", s.key_expr())).unwrap(); }).wait().unwrap();
        let _s2 = a.session().declare_subscriber("naodrl/**").callback(move |s| { tx2.send(format!("a {}", s.key_expr())).unwrap(); }).wait().unwrap();
        std::thread::sleep(Duration::from_millis(300));
        b.session().put("naodrl/x/state", vec![1u8]).wait().unwrap();
        for _ in 0..2 { eprintln!("{:?}", rx.recv_timeout(Duration::from_secs(2))); }
    }
}
