//! Opening a zenoh session: the loopback default, or a configuration file.
//!
//! The embedded default keeps everything on this machine and survives any process leaving:
//! - every process is a zenoh peer with a listener of its own on `127.0.0.1`; multicast
//!   scouting is off, so nothing is sent to the network;
//! - the processes of one machine meet at one endpoint, `tcp/127.0.0.1:7447` by default: the
//!   first process listens there ([`SessionRole::Listening`]); the next ones find the port
//!   taken, listen on a port of their own (`tcp/127.0.0.1:0`) and connect to the meeting
//!   point ([`SessionRole::Connected`]);
//! - gossip scouting is on (multihop), so each peer learns the others' listeners through the
//!   meeting point and connects to them directly: the processes form a full mesh, and when any
//!   one of them leaves, the first included, the others still hear each other. The connected
//!   ones keep retrying the meeting point, so a process that takes the port later joins
//!   everyone;
//! - the link lease is [`SessionConfig::lease_ms`] (1 s by default instead of zenoh's 10 s,
//!   keep-alives every quarter lease), so a lost peer, and with it its liveliness tokens, is
//!   noticed within about a second.
//!
//! The configuration is built through zenoh's own [`zenoh::Config`] (one
//! [`zenoh::Config::insert_json5`] per key, values serialized by serde_json), not by
//! formatting a JSON5 document, and the endpoint is checked as a zenoh
//! [`EndPoint`](zenoh::config::EndPoint) first. A JSON5 file
//! ([`SessionConfig::config_file`], the CLI's `--zenoh-config PATH`) replaces the default
//! entirely and is the only way packets leave the machine.

use std::path::PathBuf;
use std::str::FromStr;

use zenoh::Wait;

use crate::LinkError;

/// The default meeting endpoint of the processes of one machine.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// The environment variable that moves the meeting endpoint (e.g. `tcp/127.0.0.1:17447`),
/// for the processes that have no flag for it: the FMUs, the runner, the bench.
pub const ENDPOINT_ENV: &str = "NAODRL_ZENOH_ENDPOINT";

/// The meeting endpoint [`ENDPOINT_ENV`] asks for; unset and empty both mean none.
pub fn endpoint_from_env() -> Option<String> {
    std::env::var(ENDPOINT_ENV).ok().filter(|e| !e.is_empty())
}

/// The listener of a process that did not get the meeting endpoint: any free port.
const OWN_LISTENER: &str = "tcp/127.0.0.1:0";

/// How to open a session.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionConfig {
    /// The loopback meeting endpoint (`tcp/127.0.0.1:<port>`); tests use private ports.
    pub endpoint: String,
    /// Link lease, ms (default 1000; zenoh's own default is 10 000).
    pub lease_ms: u64,
    /// A zenoh JSON5 configuration file that replaces the loopback default.
    pub config_file: Option<PathBuf>,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            endpoint: DEFAULT_ENDPOINT.to_owned(),
            lease_ms: 1000,
            config_file: None,
        }
    }
}

impl SessionConfig {
    /// A process's session: the meeting endpoint `endpoint` (a command's flag), else
    /// [`ENDPOINT_ENV`]'s, else the default; a configuration file replaces the loopback
    /// default entirely.
    pub fn of_process(endpoint: Option<&str>, config_file: Option<PathBuf>) -> SessionConfig {
        SessionConfig {
            endpoint: endpoint
                .map(str::to_owned)
                .or_else(endpoint_from_env)
                .unwrap_or_else(|| DEFAULT_ENDPOINT.to_owned()),
            config_file,
            ..SessionConfig::default()
        }
    }
}

fn insert(
    config: &mut zenoh::Config,
    key: &str,
    value: serde_json::Value,
) -> Result<(), LinkError> {
    config
        .insert_json5(key, &value.to_string())
        .map_err(|source| LinkError::Config { path: None, source })
}

impl SessionConfig {
    /// The loopback default on another port (for tests and benches).
    pub fn loopback(port: u16) -> Self {
        Self {
            endpoint: format!("tcp/127.0.0.1:{port}"),
            ..Self::default()
        }
    }

    /// The loopback configuration: listening on the meeting endpoint (`meeting_point`), or
    /// listening on a port of its own and connecting to the meeting endpoint.
    pub fn loopback_config(&self, meeting_point: bool) -> Result<zenoh::Config, LinkError> {
        zenoh::config::EndPoint::from_str(&self.endpoint)
            .map_err(|source| LinkError::Config { path: None, source })?;
        let (listen, connect): (Vec<&str>, Vec<&str>) = if meeting_point {
            (vec![&self.endpoint], vec![])
        } else {
            (vec![OWN_LISTENER], vec![&self.endpoint])
        };
        use serde_json::json;
        let mut c = zenoh::Config::default();
        insert(&mut c, "mode", json!("peer"))?;
        insert(&mut c, "listen/endpoints", json!(listen))?;
        insert(&mut c, "listen/exit_on_failure", json!(true))?;
        insert(&mut c, "connect/endpoints", json!(connect))?;
        // Wait up to 2 s for the meeting point at start, then keep retrying it in the
        // background: whoever holds the port next is joined.
        insert(&mut c, "connect/timeout_ms", json!(2000))?;
        insert(&mut c, "connect/exit_on_failure", json!(false))?;
        insert(
            &mut c,
            "connect/retry",
            json!({ "period_init_ms": 100, "period_max_ms": 1000, "period_increase_factor": 2.0 }),
        )?;
        insert(&mut c, "scouting/multicast/enabled", json!(false))?;
        insert(&mut c, "scouting/gossip/enabled", json!(true))?;
        insert(&mut c, "scouting/gossip/multihop", json!(true))?;
        insert(&mut c, "transport/link/tx/lease", json!(self.lease_ms))?;
        insert(&mut c, "transport/link/tx/keep_alive", json!(4))?;
        // A full queue drops a `Drop` message at once instead of after 1 ms: the
        // controller's path never waits on a slow subscriber.
        insert(
            &mut c,
            "transport/link/tx/queue/congestion_control/drop/wait_before_drop",
            json!(0),
        )?;
        Ok(c)
    }
}

/// How a session came to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SessionRole {
    /// It listens on the loopback meeting endpoint (the port was free).
    Listening,
    /// It listens on a port of its own and connected to the meeting endpoint.
    Connected,
    /// It follows a configuration file.
    FromFile,
}

/// An open zenoh session and how it was opened.
pub struct LinkSession {
    session: zenoh::Session,
    role: SessionRole,
}

impl std::fmt::Debug for LinkSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinkSession")
            .field("zid", &self.session.zid().to_string())
            .field("role", &self.role)
            .finish()
    }
}

impl LinkSession {
    /// Opens a session: from the configuration file if one is given; otherwise listening on
    /// the loopback meeting endpoint, or, if that port is taken, listening on a port of its
    /// own and connecting to it.
    pub fn open(cfg: &SessionConfig) -> Result<Self, LinkError> {
        if let Some(path) = &cfg.config_file {
            let config = zenoh::Config::from_file(path).map_err(|source| LinkError::Config {
                path: Some(path.clone()),
                source,
            })?;
            let session = zenoh::open(config)
                .wait()
                .map_err(LinkError::zenoh(format!("open with {}", path.display())))?;
            return Ok(Self {
                session,
                role: SessionRole::FromFile,
            });
        }
        match zenoh::open(cfg.loopback_config(true)?).wait() {
            Ok(session) => Ok(Self {
                session,
                role: SessionRole::Listening,
            }),
            Err(listen_err) => {
                let session = zenoh::open(cfg.loopback_config(false)?)
                    .wait()
                    .map_err(|e| LinkError::Zenoh {
                        what: format!(
                            "listen on {ep} failed ({listen_err}), connect to {ep}",
                            ep = cfg.endpoint
                        ),
                        source: e,
                    })?;
                Ok(Self {
                    session,
                    role: SessionRole::Connected,
                })
            }
        }
    }

    /// The zenoh session.
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// Whether it listens, connected, or follows a file.
    pub fn role(&self) -> SessionRole {
        self.role
    }

    /// Closes the session (its liveliness tokens disappear at once for the others).
    pub fn close(self) -> Result<(), LinkError> {
        self.session
            .close()
            .wait()
            .map_err(LinkError::zenoh("close session"))
    }
}
