//! Value references of the controller's variables, one handle per variable.

use fmi2::{BooleanRef, IntegerRef, RealRef, StringRef};

/// Input: robot-ball distance rho (mm); x for the mountain car.
pub const RHO: RealRef = RealRef(0);
/// Input: ball bearing gamma (deg); xdot for the mountain car.
pub const GAMMA: RealRef = RealRef(1);
/// Input: robot-ball-target angle phi (deg); y for the mountain car.
pub const PHI: RealRef = RealRef(2);
/// Input: ball-target distance psi (mm); ydot for the mountain car.
pub const PSI: RealRef = RealRef(3);
/// Input: reward of agent x.
pub const REWARD_X: RealRef = RealRef(4);
/// Input: reward of agent y.
pub const REWARD_Y: RealRef = RealRef(5);
/// Input: reward of agent theta.
pub const REWARD_THETA: RealRef = RealRef(6);
/// Output: forward speed command (mm/s); fx for the mountain car.
pub const VX: RealRef = RealRef(7);
/// Output: sideways speed command (mm/s); fy for the mountain car.
pub const VY: RealRef = RealRef(8);
/// Output: turn rate command (deg/s).
pub const VTHETA: RealRef = RealRef(9);
/// Output: exploration probability of the current episode.
pub const EPSILON: RealRef = RealRef(10);
/// Output: transfer probability of the current episode.
pub const BETA: RealRef = RealRef(11);
/// Parameter: learning rate alpha.
pub const ALPHA: RealRef = RealRef(12);
/// Parameter: trace decay lambda.
pub const LAMBDA: RealRef = RealRef(13);
/// Parameter: discount gamma (named `discount` in the FMU: `gamma` is the bearing input).
pub const DISCOUNT: RealRef = RealRef(14);
/// Parameter: initial exploration probability.
pub const EPSILON0: RealRef = RealRef(15);
/// Parameter: decay factor of Eq. 3.
pub const DEC: RealRef = RealRef(16);
/// Parameter: initial transfer probability.
pub const BETA0: RealRef = RealRef(17);
/// Parameter: NeASh scale factor.
pub const NEASH_RHO: RealRef = RealRef(18);
/// Parameter: initial Q when `paper_q0` is false.
pub const Q0: RealRef = RealRef(19);
/// Parameters: Eq. 5 gains, row-major (vx, vy, vtheta) x (rho, gamma, phi), reals 20..=28.
pub const GAINS: [RealRef; 9] = [
    RealRef(20),
    RealRef(21),
    RealRef(22),
    RealRef(23),
    RealRef(24),
    RealRef(25),
    RealRef(26),
    RealRef(27),
    RealRef(28),
];
/// Parameters: Eq. 5 offsets of vx, vy, vtheta.
pub const OFFSETS: [RealRef; 3] = [RealRef(29), RealRef(30), RealRef(31)];
/// Parameter: initial softmax temperature.
pub const TAU0: RealRef = RealRef(32);

/// Output: completed episodes.
pub const EPISODE: IntegerRef = IntegerRef(0);
/// Output: learning updates made.
pub const UPDATES: IntegerRef = IntegerRef(1);
/// Output: steps rejected for non-finite inputs.
pub const REJECTED: IntegerRef = IntegerRef(2);
/// Parameter: maxEpisodes of Eq. 3.
pub const MAX_EPISODES: IntegerRef = IntegerRef(3);
/// Parameter: seed.
pub const SEED: IntegerRef = IntegerRef(4);
/// Parameter: publish every Nth step's telemetry.
pub const TELEMETRY_DECIMATION: IntegerRef = IntegerRef(5);
/// Parameter: which random draws the agents share (codes in `params::DRAWS`).
pub const DRAWS: IntegerRef = IntegerRef(6);
/// Parameter: exploration rule (codes in `params::EXPLORATION`).
pub const EXPLORATION: IntegerRef = IntegerRef(7);
/// Parameter: NeASh without transfer (codes in `params::NEASH_EXPLOIT`).
pub const NEASH_EXPLOIT: IntegerRef = IntegerRef(8);
/// Parameter: what NeASh's rho means (codes in `params::NEASH_SPREAD`).
pub const NEASH_SPREAD: IntegerRef = IntegerRef(9);
/// Parameter: an episode's first action (codes in `params::FIRST_ACTION`).
pub const FIRST_ACTION: IntegerRef = IntegerRef(10);

/// Input: the plant's episode ended at this step.
pub const DONE: BooleanRef = BooleanRef(0);
/// Parameter: learning on.
pub const LEARNING: BooleanRef = BooleanRef(1);
/// Parameter: the paper's per-scheme initial Q.
pub const PAPER_Q0: BooleanRef = BooleanRef(2);
/// Parameter: greedy ties broken at random.
pub const RANDOM_TIES: BooleanRef = BooleanRef(3);
/// Parameter: publish telemetry on zenoh.
pub const TELEMETRY: BooleanRef = BooleanRef(4);
/// Input: the episode that `done` ends was truncated (bootstrap), not terminal.
pub const TRUNCATED: BooleanRef = BooleanRef(5);
/// Parameter: traces accumulate the raw RBF activations.
pub const RAW_TRACE_ACTIVATIONS: BooleanRef = BooleanRef(6);
/// Parameter: the authors' per-episode step factor.
pub const STEP_RAMP: BooleanRef = BooleanRef(7);
/// Input: the plant's ball is rolling after a push: no update at this step.
pub const ROLLING: BooleanRef = BooleanRef(8);

/// Parameter: task preset (Enumeration of [`TASKS`]).
pub const TASK: IntegerRef = IntegerRef(20);
/// Parameter: scheme (Enumeration of [`SCHEMES`]).
pub const SCHEME: IntegerRef = IntegerRef(21);
/// Parameter: source of knowledge (Enumeration of [`SOURCES`]).
pub const SOURCE: IntegerRef = IntegerRef(22);

/// The items of `task`, in value order (1, 2, ...).
pub const TASKS: [&str; 3] = ["kicking", "dribbling", "mountain-car-3d"];
/// The items of `scheme`.
pub const SCHEMES: [&str; 5] = ["Ind", "CoSh", "NeASh", "CRL", "Src"];
/// The items of `source`.
pub const SOURCES: [&str; 5] = ["kicking-hq", "kicking-lq", "dribbling", "linear", "none"];
/// Parameter: policy file to start from.
pub const POLICY_IN: StringRef = StringRef(3);
/// Parameter: policy file written at termination.
pub const POLICY_OUT: StringRef = StringRef(4);
/// Parameter: a whole drl configuration as TOML.
pub const CONFIG: StringRef = StringRef(5);
/// Parameter: run id of the telemetry keys.
pub const RUN_ID: StringRef = StringRef(6);
/// Parameter: a zenoh JSON5 configuration file for the telemetry.
pub const ZENOH_CONFIG: StringRef = StringRef(7);
