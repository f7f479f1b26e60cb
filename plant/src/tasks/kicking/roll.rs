//! The kicked ball's roll: in closed form, period by period within the push's step, or one
//! plant step a period as the authors' code does ([`super::RollOut`]).

use nalgebra::Point2;
use rand::Rng;

use super::{kicked_end, GoalTest, KickEnds, KickedBall, Kicking, KickingParams, Roll, RollSpeed};
use crate::field::FieldParams;
use crate::metrics::EndCause;
use crate::soccer::{Models, SoccerWorld};
use crate::tasks::TaskStep;

/// [`super::RollOut::Instant`]: the robot stops, the ball's straight path is solved in closed form.
pub(super) fn instantly(
    w: &mut SoccerWorld,
    p: &KickingParams,
    field: &FieldParams,
) -> (EndCause, Point2<f64>) {
    w.walk.stop();
    let path = field.ball_path(
        &w.ball.pos,
        &w.ball.direction,
        w.ball.stopping_distance(p.soccer.ball_decel),
    );
    w.ball.pos = path.end;
    w.ball.vel *= 0.0;
    let end = if path.goal {
        EndCause::Goal
    } else if path.leaves_field {
        EndCause::Wide
    } else {
        EndCause::Stopped
    };
    (end, path.end)
}

/// What one period of the roll did to the ball.
enum Rolled {
    /// Scored, at this point.
    Goal(Point2<f64>),
    /// Left the field (only an end under [`KickEnds::Eq2`]).
    Wide(Point2<f64>),
    /// Still rolling, or at rest.
    On,
}

/// One control period of the roll: the robot commanded to zero (it slows at its rate
/// limit; it does not touch the ball again), the ball moved `v Ts` with the speed of the
/// period's start, its speed dropped as [`KickingParams::roll_speed`] says, then the goal
/// test as [`KickingParams::goal_test`] says.
fn roll_period<R: Rng>(
    w: &mut SoccerWorld,
    p: &KickingParams,
    m: Models<'_>,
    field: &FieldParams,
    rng: &mut R,
) -> Rolled {
    let period = m.walk.period;
    let dt = period / f64::from(m.walk.substeps);
    let v = w.command_period([0.0; 3], m, rng);
    for _ in 0..m.walk.substeps {
        w.walk.substep(v, dt, m.realism);
    }
    let before = w.ball.pos;
    let speed = w.ball.speed();
    w.ball.pos += w.ball.vel * period;
    let a = p.soccer.ball_decel;
    let slower = match p.roll_speed {
        RollSpeed::Linear => speed - a * period,
        RollSpeed::Energy => (speed * speed - 2.0 * a * period * speed).max(0.0).sqrt(),
    };
    w.ball.vel = w.ball.direction * slower.max(0.0);
    let after = w.ball.pos;
    let line = field.length / 2.0;
    let scored = match p.goal_test {
        GoalTest::Crossing if before.x < line && after.x >= line => {
            // The path is straight: interpolate the crossing point exactly.
            let f = (line - before.x) / (after.x - before.x);
            Some(Point2::new(line, before.y + f * (after.y - before.y)))
        }
        GoalTest::PastLine if after.x >= line => Some(after),
        _ => None,
    };
    if let Some(at) = scored.filter(|at| at.y.abs() < field.goal_half_width) {
        if p.goal_test == GoalTest::Crossing {
            // Stopped at the line (the authors' ball rolls on past it, still moving).
            w.ball.pos = at;
            w.ball.vel *= 0.0;
        }
        return Rolled::Goal(at);
    }
    if p.ends == KickEnds::Eq2 && !field.contains(&after) {
        w.ball.vel *= 0.0;
        return Rolled::Wide(after);
    }
    Rolled::On
}

/// [`super::RollOut::RealTime`]: control periods with a zero command until the ball stops, scores,
/// or (under [`KickEnds::Eq2`]) leaves the field, all within the push's step; at the episode's
/// timeout (however slow the ball) it ends as a timeout.
pub(super) fn in_real_time<R: Rng>(
    w: &mut SoccerWorld,
    p: &KickingParams,
    m: Models<'_>,
    field: &FieldParams,
    rng: &mut R,
) -> (EndCause, Point2<f64>) {
    loop {
        match roll_period(w, p, m, field, rng) {
            Rolled::Goal(at) => return (EndCause::Goal, at),
            Rolled::Wide(at) => return (EndCause::Wide, at),
            Rolled::On if w.ball.speed() == 0.0 => return (stopped(w, field), w.ball.pos),
            Rolled::On if w.time >= p.soccer.max_time - 1e-9 => {
                return (EndCause::Timeout, w.ball.pos)
            }
            Rolled::On => {}
        }
    }
}

/// Stopped on the field, or at rest off it (wide).
fn stopped(w: &SoccerWorld, field: &FieldParams) -> EndCause {
    if field.contains(&w.ball.pos) {
        EndCause::Stopped
    } else {
        EndCause::Wide
    }
}

/// [`super::RollOut::PerPeriod`]: one period of the roll as a plant step. A ball already at rest
/// when the period starts ends the episode (the authors' stop test, one period after the
/// halt); a goal ends it at once with the goal bonus; else the period's reward and the
/// ordinary ends.
pub(super) fn period<R: Rng>(
    k: &mut Kicking,
    roll: Roll,
    p: &KickingParams,
    m: Models<'_>,
    field: &FieldParams,
    rng: &mut R,
) -> TaskStep {
    let halted = k.world.ball.speed() == 0.0;
    let end = match roll_period(&mut k.world, p, m, field, rng) {
        Rolled::Goal(at) => Some((EndCause::Goal, at)),
        Rolled::Wide(at) => Some((EndCause::Wide, at)),
        Rolled::On if halted => Some((stopped(&k.world, field), k.world.ball.pos)),
        Rolled::On => None,
    };
    let Some((end, pos)) = end else {
        return k.ordinary_end(p, m, field, rng);
    };
    let ball = KickedBall {
        end,
        pos,
        alpha_error: roll.alpha_error,
    };
    kicked_end(&k.world, &ball, p, m, field, rng)
}
