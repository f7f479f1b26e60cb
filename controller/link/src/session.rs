//! Opening a zenoh session: the loopback default, or a configuration file.
//!
//! The embedded default keeps everything on this machine:
//! - multicast and gossip scouting off, no listener but the one below;
//! - the processes of one machine meet at one endpoint, `tcp/127.0.0.1:7447` by default: the
//!   first process to start opens a peer session listening there; the next ones find the
//!   port taken and open client sessions connected to it. A peer routes between its clients
//!   (two peers connected to a third would not hear each other with gossip off), so every
//!   process, and any zenoh client connecting to that endpoint (e.g. a Python
//!   `eclipse-zenoh` session in client mode), hears everything;
//! - the link lease is [`SessionConfig::lease_ms`] (1 s by default instead of zenoh's 10 s,
//!   keep-alives every quarter lease), so a lost peer, and with it its liveliness tokens, is
//!   noticed within about a second.
//!
//! When the listening process exits, the others lose their meeting point: start the
//! long-lived process (e.g. the recorder or a `zenohd` router) first, or point everyone at a
//! router with a configuration file. A JSON5 file ([`SessionConfig::config_file`], the CLI's
//! `--zenoh-config PATH`) replaces the default entirely and is the only way packets leave the
//! machine.

use std::path::PathBuf;

use zenoh::Wait;

use crate::LinkError;

/// The default meeting endpoint of the processes of one machine.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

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
    /// The loopback default on another port (for tests and benches).
    pub fn loopback(port: u16) -> Self {
        Self {
            endpoint: format!("tcp/127.0.0.1:{port}"),
            ..Self::default()
        }
    }

    /// The JSON5 text of the loopback configuration, listening or connecting.
    pub fn loopback_json5(&self, listen: bool) -> String {
        let (mode, listen_eps, connect_eps) = if listen {
            ("peer", format!("[\"{}\"]", self.endpoint), "[]".to_owned())
        } else {
            (
                "client",
                "[]".to_owned(),
                format!("[\"{}\"]", self.endpoint),
            )
        };
        format!(
            r#"{{
  mode: "{mode}",
  listen: {{ endpoints: {listen_eps}, exit_on_failure: true }},
  connect: {{ endpoints: {connect_eps}, timeout_ms: 2000, exit_on_failure: true }},
  scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }},
  transport: {{ link: {{ tx: {{ lease: {lease}, keep_alive: 4 }} }} }},
}}"#,
            lease = self.lease_ms
        )
    }
}

/// How a session came to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SessionRole {
    /// It listens on the loopback endpoint (it was first).
    Listening,
    /// It connected to the process listening on the loopback endpoint.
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

fn parse(json5: &str) -> Result<zenoh::Config, LinkError> {
    zenoh::Config::from_json5(json5).map_err(|source| LinkError::Config { path: None, source })
}

impl LinkSession {
    /// Opens a session: from the configuration file if one is given; otherwise listening on
    /// the loopback endpoint, or, if that port is taken, connecting to it.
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
        match zenoh::open(parse(&cfg.loopback_json5(true))?).wait() {
            Ok(session) => Ok(Self {
                session,
                role: SessionRole::Listening,
            }),
            Err(listen_err) => {
                let session = zenoh::open(parse(&cfg.loopback_json5(false))?)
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
