//! Key expressions.
//!
//! | key expression                  | payload                              |
//! |---------------------------------|--------------------------------------|
//! | `naodrl/robot/<robot>/state`        | [`RobotState`](crate::RobotState)    |
//! | `naodrl/robot/<robot>/cmd/walk`     | [`WalkCommand`](crate::WalkCommand)  |
//! | `naodrl/robot/<robot>/alive/bridge` | liveliness token of the bridge       |
//! | `naodrl/robot/<robot>/alive/robot`  | liveliness token of the robot side   |
//! | `naodrl/run/<run>/telemetry`        | [`StepTelemetry`](crate::StepTelemetry) |
//! | `naodrl/run/<run>/episode`          | [`EpisodeSummary`](crate::EpisodeSummary) (the runner) |
//! | `naodrl/run/<run>/controller`       | [`ControllerEpisode`](crate::ControllerEpisode) (the controller FMU) |
//!
//! Robots and runs have a prefix each, so that a robot and a run of the same name never share
//! a key. Everything naodrl says lies under [`ALL`] (`naodrl/**`). Ids are one chunk of a key:
//! they must be non-empty and free of `/`, `*`, `$`, `?`, `#` and whitespace.

use crate::LinkError;

/// Every naodrl key.
pub const ALL: &str = "naodrl/**";

/// Checks that `id` can stand as one chunk of a key expression.
pub fn check_id(id: &str) -> Result<&str, LinkError> {
    let reason = if id.is_empty() {
        Some("empty")
    } else if id.contains(['/', '*', '$', '?', '#']) {
        Some("contains one of / * $ ? #")
    } else if id.chars().any(char::is_whitespace) {
        Some("contains whitespace")
    } else {
        None
    };
    match reason {
        Some(reason) => Err(LinkError::InvalidId {
            id: id.to_owned(),
            reason,
        }),
        None => Ok(id),
    }
}

/// One function a key: `name(id)` checks the id and fills it into the key.
macro_rules! keys {
    ($($(#[$doc:meta])* $name:ident($id:ident) => $key:literal;)*) => {$(
        $(#[$doc])*
        pub fn $name($id: &str) -> Result<String, LinkError> {
            Ok(format!($key, check_id($id)?))
        }
    )*};
}

keys! {
    /// `naodrl/robot/<robot>/state`.
    state(robot) => "naodrl/robot/{}/state";
    /// `naodrl/robot/<robot>/cmd/walk`.
    walk_command(robot) => "naodrl/robot/{}/cmd/walk";
    /// `naodrl/robot/<robot>/alive/bridge`.
    alive_bridge(robot) => "naodrl/robot/{}/alive/bridge";
    /// `naodrl/robot/<robot>/alive/robot`.
    alive_robot(robot) => "naodrl/robot/{}/alive/robot";
    /// `naodrl/run/<run>/telemetry`.
    telemetry(run) => "naodrl/run/{}/telemetry";
    /// `naodrl/run/<run>/episode`.
    episode(run) => "naodrl/run/{}/episode";
    /// `naodrl/run/<run>/controller`.
    controller_episode(run) => "naodrl/run/{}/controller";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_built_and_ids_checked() {
        assert_eq!(state("nao1").unwrap(), "naodrl/robot/nao1/state");
        assert_eq!(walk_command("nao1").unwrap(), "naodrl/robot/nao1/cmd/walk");
        assert_eq!(telemetry("r7").unwrap(), "naodrl/run/r7/telemetry");
        assert_eq!(episode("r7").unwrap(), "naodrl/run/r7/episode");
        assert_eq!(
            controller_episode("r7").unwrap(),
            "naodrl/run/r7/controller"
        );
        assert_eq!(alive_bridge("a").unwrap(), "naodrl/robot/a/alive/bridge");
        assert_eq!(alive_robot("a").unwrap(), "naodrl/robot/a/alive/robot");
        for bad in ["", "a/b", "a*", "$x", "a b", "q?", "#"] {
            assert!(
                matches!(state(bad), Err(LinkError::InvalidId { .. })),
                "{bad:?}"
            );
        }
    }
}
