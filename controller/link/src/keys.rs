//! Key expressions.
//!
//! | key expression                  | payload                              |
//! |---------------------------------|--------------------------------------|
//! | `naodrl/<robot>/state`          | [`RobotState`](crate::RobotState)    |
//! | `naodrl/<robot>/cmd/walk`       | [`WalkCommand`](crate::WalkCommand)  |
//! | `naodrl/<run>/telemetry`        | [`StepTelemetry`](crate::StepTelemetry) |
//! | `naodrl/<run>/episode`          | [`EpisodeSummary`](crate::EpisodeSummary) |
//! | `naodrl/<robot>/alive/bridge`   | liveliness token of the bridge       |
//! | `naodrl/<robot>/alive/robot`    | liveliness token of the robot side   |
//!
//! Everything naodrl says lies under [`ALL`] (`naodrl/**`). Ids are one chunk of a key: they
//! must be non-empty and free of `/`, `*`, `$`, `?`, `#` and whitespace.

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

/// `naodrl/<robot>/state`.
pub fn state(robot: &str) -> Result<String, LinkError> {
    Ok(format!("naodrl/{}/state", check_id(robot)?))
}

/// `naodrl/<robot>/cmd/walk`.
pub fn walk_command(robot: &str) -> Result<String, LinkError> {
    Ok(format!("naodrl/{}/cmd/walk", check_id(robot)?))
}

/// `naodrl/<run>/telemetry`.
pub fn telemetry(run: &str) -> Result<String, LinkError> {
    Ok(format!("naodrl/{}/telemetry", check_id(run)?))
}

/// `naodrl/<run>/episode`.
pub fn episode(run: &str) -> Result<String, LinkError> {
    Ok(format!("naodrl/{}/episode", check_id(run)?))
}

/// `naodrl/<robot>/alive/bridge`.
pub fn alive_bridge(robot: &str) -> Result<String, LinkError> {
    Ok(format!("naodrl/{}/alive/bridge", check_id(robot)?))
}

/// `naodrl/<robot>/alive/robot`.
pub fn alive_robot(robot: &str) -> Result<String, LinkError> {
    Ok(format!("naodrl/{}/alive/robot", check_id(robot)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_built_and_ids_checked() {
        assert_eq!(state("nao1").unwrap(), "naodrl/nao1/state");
        assert_eq!(walk_command("nao1").unwrap(), "naodrl/nao1/cmd/walk");
        assert_eq!(telemetry("r7").unwrap(), "naodrl/r7/telemetry");
        assert_eq!(episode("r7").unwrap(), "naodrl/r7/episode");
        assert_eq!(alive_bridge("a").unwrap(), "naodrl/a/alive/bridge");
        assert_eq!(alive_robot("a").unwrap(), "naodrl/a/alive/robot");
        for bad in ["", "a/b", "a*", "$x", "a b", "q?", "#"] {
            assert!(
                matches!(state(bad), Err(LinkError::InvalidId { .. })),
                "{bad:?}"
            );
        }
    }
}
