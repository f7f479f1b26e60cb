//! The walking engine's state machine: stand, start, walk, stop.
//!
//! Each phase is planned once, at its start, and is then a closed form of the time into it,
//! so `advance` only moves a clock and any `dt` gives the same states.
//!
//! - **Walking** (single support, `step_duration`): the request and the swing foot's landing
//!   come from the command ([`crate::steps`]); the CoM is the pendulum over a pivot chosen so
//!   that the divergent component ends the phase where the next steps need it, the discounted
//!   sum of the steps ahead (`sum E^-j d_j`, `E = e^(T/Tc)`, previewed with the command held).
//!   The footsteps are exactly the limited ones; the pivot (the ZMP) shifts a little off the
//!   sole's centre only when the command changes, and any CoM state is caught in one step.
//! - **Starting** (double support): the same rule from rest, the pivot between the feet.
//! - **Stopping** (double support, after a zero step with a zero command): the pendulum over
//!   the feet's midpoint, less a quintic for its residue, brings the CoM to rest there; then
//!   **Standing**. The zero step before it was planned
//!   knowing the stop, so the divergent component arrives at the feet's midpoint.

use nalgebra::{Isometry2, Vector2};
use serde::{Deserialize, Serialize};

mod frame;

pub use frame::Frame;

use crate::lipm::{pendulum, pivot_for, stop, Motion};
use crate::steps::{first_swing, landing, next_request, step_for, Side};
use crate::GaitParams;

/// What the walk is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Mode {
    /// At rest, both feet side by side, the CoM between them.
    #[default]
    Standing,
    /// Double support: the CoM leaves rest toward the first support foot.
    Starting,
    /// Single support on [`Gait::support`]; the other foot swings.
    Walking,
    /// Double support: the CoM comes to rest between the feet.
    Stopping,
}

/// The shortest phase `advance` accepts, s: a guard so invalid parameters cannot stall it.
const MIN_DURATION: f64 = 1e-3;

/// The body dimensions the queries need, taken from the parameters at each phase start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Body {
    pendulum_height: f64,
    hip_height: f64,
    hip_offset_y: f64,
    hip_offset_z: f64,
    thigh: f64,
    tibia: f64,
    foot_height: f64,
    sole_forward: f64,
}

impl Body {
    fn of(p: &GaitParams) -> Self {
        Self {
            pendulum_height: p.pendulum_height,
            hip_height: p.hip_height,
            hip_offset_y: p.hip_offset_y,
            hip_offset_z: p.hip_offset_z,
            thigh: p.thigh,
            tibia: p.tibia,
            foot_height: p.foot_height,
            sole_forward: p.sole_forward,
        }
    }
}

/// The whole walking engine: a `Copy` value that serializes, so a snapshot continues bit for
/// bit. Poses are in the field frame, mm and rad; the ground is `z = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gait {
    /// The command to track, `[vx mm/s, vy mm/s, vtheta rad/s]`.
    target: [f64; 3],
    mode: Mode,
    /// The support foot (Walking), the first one (Starting), the last one (Stopping).
    support: Side,
    /// Time into the phase, s, in `[0, duration)`.
    time: f64,
    duration: f64,
    /// The pendulum's time constant `sqrt(z / g)`, s.
    tc: f64,
    /// The swing foot's apex, mm.
    lift: f64,
    /// The CoM at the phase start.
    start: Motion,
    /// The pendulum's pivot (Starting, Walking) or the rest point (Stopping, Standing).
    pivot: Vector2<f64>,
    /// Each foot's last planted sole pose, `[left, right]`.
    feet: [Isometry2<f64>; 2],
    /// Where the swing foot lands (Walking).
    landing: Isometry2<f64>,
    /// The current (or last) step's request `[x mm, y mm, turn rad]`.
    request: [f64; 3],
    /// The current step was planned to end in the stop (a zero step under a zero command),
    /// and its CoM aimed for it.
    stop_after: bool,
    steps: u64,
    body: Body,
}

/// The offset `(0, s)` as an isometry.
fn beside(s: f64) -> Isometry2<f64> {
    Isometry2::new(Vector2::new(0.0, s), 0.0)
}

impl Gait {
    /// Standing at `pose` (the body frame on the ground): the soles `hip_offset_y` to each
    /// side, the CoM above the pose's origin at rest.
    pub fn standing(pose: Isometry2<f64>, p: &GaitParams) -> Self {
        let w = p.hip_offset_y;
        let origin = pose.translation.vector;
        let mut g = Self {
            target: [0.0; 3],
            mode: Mode::Standing,
            support: Side::Left,
            time: 0.0,
            duration: p.step_duration.max(MIN_DURATION),
            tc: (p.pendulum_height / p.gravity).sqrt(),
            lift: p.foot_lift,
            start: Motion {
                pos: origin,
                ..Motion::default()
            },
            pivot: origin,
            feet: [pose * beside(w), pose * beside(-w)],
            landing: pose * beside(w),
            request: [0.0; 3],
            stop_after: false,
            steps: 0,
            body: Body::of(p),
        };
        g.landing = g.feet[0];
        g
    }

    /// Sets the walk velocity to track, `[vx mm/s, vy mm/s, vtheta rad/s]` in the body frame.
    /// It takes effect at the next step (steps are planned when they begin); it is clamped to
    /// the step and change limits there. A non-finite component counts as 0.
    pub fn set_target(&mut self, v: [f64; 3]) {
        self.target = v.map(|a| if a.is_finite() { a } else { 0.0 });
    }

    /// The command being tracked.
    pub fn target(&self) -> [f64; 3] {
        self.target
    }

    /// Advances by `dt` s (any `dt > 0`; a non-positive or non-finite `dt` does nothing).
    /// Phase changes inside `dt` happen at their exact times; the cost grows with
    /// `dt / step_duration` only.
    pub fn advance(&mut self, dt: f64, p: &GaitParams) {
        if !(dt > 0.0 && dt.is_finite()) {
            return;
        }
        let mut left = dt;
        loop {
            if self.mode == Mode::Standing {
                if self.target == [0.0; 3] {
                    return;
                }
                self.begin_start(p);
            }
            let rest = self.duration - self.time;
            if left < rest {
                self.time += left;
                return;
            }
            left -= rest;
            self.time = self.duration;
            self.finish_phase(p);
        }
    }

    /// Ends the current phase (its clock at `duration`) and begins the next.
    fn finish_phase(&mut self, p: &GaitParams) {
        let end = self.motion();
        match self.mode {
            Mode::Standing => {}
            Mode::Stopping => {
                self.mode = Mode::Standing;
                self.start = Motion {
                    pos: self.pivot,
                    ..Motion::default()
                };
                self.time = 0.0;
            }
            Mode::Starting | Mode::Walking => {
                // A start always takes its first step: its CoM is already on the way to the
                // support foot, and only a step's preview can aim it back between the feet.
                let walked = self.mode == Mode::Walking;
                if walked {
                    let swing = self.support.other();
                    self.feet[swing.index()] = self.landing;
                    self.support = swing;
                    self.steps += 1;
                }
                self.begin_phase(end, p);
                if walked && self.stop_after {
                    self.begin_stopping();
                } else {
                    self.begin_walking(p);
                }
            }
        }
    }

    /// The phase-independent part of a phase's start: the clock, the constants, the CoM.
    fn begin_phase(&mut self, start: Motion, p: &GaitParams) {
        self.time = 0.0;
        self.duration = p.step_duration.max(MIN_DURATION);
        self.tc = (p.pendulum_height / p.gravity).sqrt();
        self.lift = p.foot_lift;
        self.body = Body::of(p);
        self.start = start;
    }

    /// `e^(T/Tc) - 1` of the current phase.
    fn growth(&self) -> f64 {
        (self.duration / self.tc).exp_m1()
    }

    fn begin_start(&mut self, p: &GaitParams) {
        self.begin_phase(self.motion(), p);
        self.mode = Mode::Starting;
        self.stop_after = false;
        let first = first_swing(next_request(self.target, self.request, p));
        self.support = first.other();
        let foot = self.feet[self.support.index()];
        let goal = foot.translation.vector + self.dcm_offset(foot, self.support, self.request, p);
        self.pivot = pivot_for(self.start.pos, goal, self.growth());
    }

    fn begin_walking(&mut self, p: &GaitParams) {
        self.mode = Mode::Walking;
        let swing = self.support.other();
        self.request = next_request(self.target, self.request, p);
        self.stop_after = self.target == [0.0; 3] && self.request == [0.0; 3];
        let support = self.feet[self.support.index()];
        self.landing = landing(&support, swing, step_for(self.request, swing), p);
        // The step's end: the next step's start or, before the stop, the stance's midpoint.
        let goal = if self.stop_after {
            (support.translation.vector + self.landing.translation.vector) * 0.5
        } else {
            self.landing.translation.vector + self.dcm_offset(self.landing, swing, self.request, p)
        };
        let xi0 = self.start.pos + self.start.vel * self.tc;
        self.pivot = pivot_for(xi0, goal, self.growth());
    }

    fn begin_stopping(&mut self) {
        self.mode = Mode::Stopping;
        let [l, r] = self.feet;
        self.pivot = (l.translation.vector + r.translation.vector) * 0.5;
    }

    /// The divergent component's offset from `foot`'s sole centre that a step starting on it
    /// needs: `sum_j E^-(j+1) d_j` over the pivot moves `d_j` that follow, planned with the
    /// command held, until their weight is below 1e-6 (at most 64 steps). Where a planned
    /// step ends in the stop, the last move is to the midpoint of its stance, where the stop
    /// holds the pivot.
    fn dcm_offset(
        &self,
        foot: Isometry2<f64>,
        side: Side,
        request: [f64; 3],
        p: &GaitParams,
    ) -> Vector2<f64> {
        let e = 1.0 + self.growth();
        let n = ((1e6f64).ln() / e.ln()).ceil().clamp(1.0, 64.0) as usize;
        let (mut sum, mut weight) = (Vector2::zeros(), 1.0 / e);
        let (mut foot, mut side, mut request) = (foot, side, request);
        for _ in 0..n {
            let at = foot.translation.vector;
            let swing = side.other();
            request = next_request(self.target, request, p);
            let next = landing(&foot, swing, step_for(request, swing), p);
            if self.target == [0.0; 3] && request == [0.0; 3] {
                let mid = (next.translation.vector + at) * 0.5;
                return sum + (mid - at) * weight;
            }
            sum += (next.translation.vector - at) * weight;
            weight /= e;
            (foot, side) = (next, swing);
        }
        sum
    }

    /// The CoM's ground motion now.
    fn motion(&self) -> Motion {
        match self.mode {
            Mode::Standing => self.start,
            Mode::Starting | Mode::Walking => pendulum(&self.start, self.pivot, self.tc, self.time),
            Mode::Stopping => stop(&self.start, self.pivot, self.tc, self.duration, self.time),
        }
    }

    /// What the walk is doing.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The current step's request `[x mm, y mm, turn rad]` (x a step; y and turn a two-step
    /// cycle, taken by the outer foot): the mean walk velocity is `[x, y / 2, turn / 2]` per
    /// `step_duration`.
    pub fn request(&self) -> [f64; 3] {
        self.request
    }

    /// The support foot (Walking); in the start the foot the weight moves onto, in the stop
    /// and when standing the last support foot.
    pub fn support(&self) -> Side {
        self.support
    }

    /// The phase's progress in `[0, 1)` (0 when standing).
    pub fn phase(&self) -> f64 {
        if self.mode == Mode::Standing {
            0.0
        } else {
            (self.time / self.duration).min(1.0 - f64::EPSILON)
        }
    }

    /// Support changes (footsteps landed) so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Where that foot last planted (the swing foot: where it lifted off), sole centre.
    pub fn footprint(&self, side: Side) -> Isometry2<f64> {
        self.feet[side.index()]
    }

    /// Where the swing foot will land (Walking), or the last landing.
    pub fn landing(&self) -> Isometry2<f64> {
        self.landing
    }

    /// At rest with a zero command: the feet side by side, the CoM still between them.
    pub fn is_standing(&self) -> bool {
        self.mode == Mode::Standing && self.target == [0.0; 3]
    }
}
