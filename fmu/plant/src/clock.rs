//! [`WalkClock`]: any communication step over a plant that advances one walk period at a time.
//!
//! A NAO walk engine takes a new command only at a walk-step boundary and executes it for the
//! whole period. The clock keeps that inside the plant: it latches the command at each
//! boundary, runs the per-period step (whatever the task) when a boundary is reached, and lets
//! a master step by any size. A step shorter than the period only moves the clock; a longer
//! one runs every boundary it crosses, each with the command in force then. A step equal to
//! the period runs exactly one period, as if the clock were not there.

/// Boundaries closer than this fraction of the period count as reached (masters compute
/// communication points in floating point, e.g. 0.12 + 0.08 = 0.19999999999999998).
const TOLERANCE: f64 = 1e-9;

/// Where the plant stands within its walk period, and the command it executes: part of the
/// plant's FMU state.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct WalkClock {
    /// Time since the last boundary (s), in `[0, period)`.
    phase: f64,
    /// The command latched at the last boundary (`None` before the first period starts).
    latched: Option<[f64; 3]>,
}

/// What one communication step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Advance {
    /// Walk periods run in this step (0 when the step ended between two boundaries).
    pub periods: u32,
    /// A period of this step ended the episode; the step's later boundaries were idle, so the
    /// master sees `done` at this step's end and the next episode starts in a later step.
    pub done: bool,
}

impl WalkClock {
    /// Advances by `step` s with the input `command` held over the step. `run` executes one
    /// period with the latched command and returns whether it ended the episode.
    pub(crate) fn advance(
        &mut self,
        period: f64,
        step: f64,
        command: [f64; 3],
        mut run: impl FnMut(&[f64; 3]) -> bool,
    ) -> Advance {
        let eps = TOLERANCE * period;
        let mut left = step;
        let mut out = Advance::default();
        while left > eps {
            if self.phase <= eps || self.latched.is_none() {
                self.phase = 0.0;
                self.latched = Some(command);
            }
            let to_boundary = period - self.phase;
            if left + eps < to_boundary {
                self.phase += left;
                break;
            }
            left -= to_boundary;
            self.phase = 0.0;
            if out.done {
                // Idle: the episode ended earlier in this step; the robot stands in the
                // terminal state until the step ends.
                continue;
            }
            let latched = self.latched.unwrap_or(command);
            out.periods += 1;
            out.done = run(&latched);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps the clock and records the commands each period ran with.
    fn drive(steps: &[(f64, f64)], done_at: Option<u32>) -> (Vec<Advance>, Vec<f64>) {
        let mut clock = WalkClock::default();
        let mut ran = Vec::new();
        let mut n = 0;
        let advances = steps
            .iter()
            .map(|&(h, u)| {
                clock.advance(0.2, h, [u, 0.0, 0.0], |c| {
                    ran.push(c[0]);
                    n += 1;
                    Some(n) == done_at
                })
            })
            .collect();
        (advances, ran)
    }

    #[test]
    fn a_step_of_one_period_runs_one_period_with_its_own_command() {
        let (adv, ran) = drive(&[(0.2, 1.0), (0.2, 2.0), (0.2, 3.0)], None);
        assert!(adv.iter().all(|a| a.periods == 1 && !a.done));
        assert_eq!(ran, [1.0, 2.0, 3.0]);
    }

    #[test]
    fn short_steps_latch_the_command_at_the_boundary() {
        let (adv, ran) = drive(&[(0.1, 1.0), (0.1, 2.0), (0.1, 3.0), (0.1, 4.0)], None);
        let periods: Vec<u32> = adv.iter().map(|a| a.periods).collect();
        assert_eq!(periods, [0, 1, 0, 1]);
        // The command set at 0.1 s is never executed: the walk latched 1.0 at 0 s, 3.0 at 0.2 s.
        assert_eq!(ran, [1.0, 3.0]);
    }

    #[test]
    fn steps_off_the_period_cross_boundaries_in_floating_point() {
        let steps: Vec<(f64, f64)> = (0..5).map(|k| (0.12, f64::from(k))).collect();
        let (adv, ran) = drive(&steps, None);
        // 0.12, 0.24, 0.36, 0.48, 0.60: boundaries at 0.2, 0.4, 0.6.
        let periods: Vec<u32> = adv.iter().map(|a| a.periods).collect();
        assert_eq!(periods, [0, 1, 0, 1, 1]);
        // Latched at 0 (step 0), at 0.2 (inside step 1: its command 1), at 0.4 (inside step 3).
        assert_eq!(ran, [0.0, 1.0, 3.0]);
    }

    #[test]
    fn long_steps_run_every_period_and_idle_after_the_end_of_an_episode() {
        let (adv, ran) = drive(&[(0.4, 1.0), (0.6, 2.0), (0.4, 3.0)], Some(3));
        assert_eq!(
            adv.iter().map(|a| (a.periods, a.done)).collect::<Vec<_>>(),
            [(2, false), (1, true), (2, false)]
        );
        assert_eq!(ran, [1.0, 1.0, 2.0, 3.0, 3.0]);
    }
}
