//! `naodrl robot`: the bridge between a robot's state and the drl controller.

use std::sync::{Arc, Mutex};

use anyhow::Context;
use link::bridge::{BallLost, Bridge, BridgeConfig, BridgeParams};
use link::keys;
use link::presence::PresenceWatch;
use link::telemetry::TelemetryPublisher;

use super::judge::KickJudge;
use super::policy::{limits_of, load_controller, scheme_name, Online, SharedPolicy};
use super::{open_session, positive_seconds, write_json, Stopper};
use crate::cli::RobotArgs;

/// Runs the bridge until `--duration` or SIGINT/SIGTERM, then commands zero once more,
/// writes `--stats` and `--save-policy`, and returns.
pub fn bridge(args: &RobotArgs) -> anyhow::Result<()> {
    positive_seconds("--timeout", args.timeout)?;
    let stopper = Stopper::install(args.duration)?;
    let controller = load_controller(args.policy.as_deref(), args.learn, args.seed)?;
    positive_seconds("--max-state-age", args.max_state_age)?;
    let ball_lost = match args.search_turn {
        None => BallLost::Stop,
        Some(vtheta) if vtheta.is_finite() => BallLost::Turn { vtheta },
        Some(v) => anyhow::bail!("--search-turn must be a number of deg/s, got {v}"),
    };
    let params = BridgeParams {
        watchdog_s: args.timeout,
        max_state_age_s: args.max_state_age,
        ball_lost,
        ..BridgeParams::with_limits(limits_of(controller.config()))
    };
    let scheme = scheme_name(controller.config().scheme);
    let session = open_session(args.endpoint.as_deref(), args.zenoh_config.as_deref())?;
    let telemetry = TelemetryPublisher::new(&session, &args.robot, args.telemetry_decimation)?;
    let mut online = Online::new(controller, Some(telemetry));
    match args.task_reward.as_deref() {
        None => {}
        Some("kicking") => online.set_judge(KickJudge::kicking(params.period_s)),
        Some(other) => anyhow::bail!("--task-reward must be kicking, got {other:?}"),
    }
    let policy = SharedPolicy(Arc::new(Mutex::new(online)));
    let who = format!("naodrl robot {}", args.robot);
    let robot_presence = PresenceWatch::start(&session, &keys::alive_robot(&args.robot)?, &who)?;
    let config = BridgeConfig {
        robot: args.robot.clone(),
        params,
        ros2_twist: args.ros2_twist.clone(),
    };
    let bridge = Bridge::start(&session, &config, policy.clone())?;
    eprintln!(
        "{who}: bridge up ({scheme}{}), watchdog {} s, state on {}, commands on {}",
        if args.learn { ", learning" } else { "" },
        params.watchdog_s,
        keys::state(&args.robot)?,
        keys::walk_command(&args.robot)?,
    );
    let cause = fmi2::items::name(&stopper.wait());
    let stats = bridge.stop_with_zero();
    eprintln!(
        "{who}: stopping ({cause}): zero command sent; {} states accepted, {} commands",
        stats.accepted, stats.commands
    );
    let online = policy.lock();
    if let Some(path) = &args.save_policy {
        online
            .controller()
            .save_policy_file(path)
            .with_context(|| format!("saving the policy to {}", path.display()))?;
    }
    if let Some(path) = &args.stats {
        let value = serde_json::json!({
            "robot": args.robot,
            "scheme": scheme,
            "learning": online.controller().learning(),
            "episode": online.controller().episode(),
            "stop": cause,
            "bridge": stats,
            "policy": online.counters(),
            "judge": online.judge().map(|j| serde_json::json!({
                "counters": j.counters(),
                "kicks": j.kicks(),
            })),
            "robot_presence": {
                "appeared": robot_presence.appeared(),
                "left": robot_presence.left(),
            },
        });
        write_json(path, &value)?;
    }
    drop(online);
    drop(robot_presence);
    session.close()?;
    Ok(())
}
