//! `naodrl rollout`: a controller (a source, or a policy file) run on the kicking plant from
//! given start poses, one episode a start, written as per-period and per-episode rows with
//! the columns of the authors' reference data (`tests/reference/authors-2d/kicking`), so that
//! anyone can hold our plant against their own simulator's logs.
//!
//! Start poses come in either frame: ours (the goal line at x = +length/2, the ball in front
//! of it), or the authors' (the same field turned by 180 deg: the goal line at x = 0, the ball
//! at x = 1500, the robot at x > 1500). The rows are written in the frame of the starts.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use drl::presets::{kicking, Simulator, SourceQuality};
use drl::source::LinearSource;
use drl::{Controller, EpisodeEnd, FirstAction, Scheme};
use nalgebra::{Isometry2, Vector2};
use nao_plant::{wrap_deg, EndCause, KickModel, Plant, PlantConfig, TaskConfig, WorldView};
use shortest::Shortest;

/// The frame of the start poses and of the rows written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Frame {
    /// Ours: the opponent goal line at x = +length/2.
    Ours,
    /// The authors': the goal line at x = 0, x growing away from it, y mirrored.
    Authors,
}

/// Which source of knowledge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SourceName {
    /// The kicking HQ source.
    KickingHq,
    /// The kicking LQ source.
    KickingLq,
}

/// What commands the robot.
#[derive(Debug, Clone)]
pub enum Actor {
    /// A source, snapped to the learners' action grid by the controller (`continuous`
    /// false: what the authors' code commands when the source acts alone), or its
    /// continuous velocity; `first`: the first command of each episode instead of the
    /// source's (their continuous run opens with (120, 0, 0)).
    Source {
        /// The source.
        source: SourceName,
        /// Its own velocity, not snapped.
        continuous: bool,
        /// The first command of an episode.
        first: Option<[f64; 3]>,
    },
    /// A policy file, acting greedily (the file's configuration says how it opens an
    /// episode).
    Policy(Vec<u8>),
}

/// The plant and the run.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// The kicking reading.
    pub model: KickModel,
    /// The NOISE level (0: every noise off); `None`: the model's.
    pub noise: Option<f64>,
    /// Seed of the plant's and the controller's generators.
    pub seed: u64,
    /// The frame of the starts and the rows.
    pub frame: Frame,
    /// Longest episode in periods (the plant's 200 s timeout ends it before, at 1000).
    pub max_steps: usize,
}

/// A start pose: mm, mm, deg, in the frame of [`Options::frame`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// The start's id.
    pub id: u64,
    /// Robot x.
    pub x: f64,
    /// Robot y.
    pub y: f64,
    /// Robot heading.
    pub theta: f64,
}

/// One control period (step 0: the start), the columns of `hq-grid-trajectories.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Period {
    /// Robot pose x, y (mm), heading (deg).
    pub robot: [f64; 3],
    /// Ball x, y (mm).
    pub ball: [f64; 2],
    /// The executed walk velocity (body frame: mm/s, mm/s, deg/s).
    pub velocity: [f64; 3],
    /// Ball speed (mm/s).
    pub ball_speed: f64,
    /// The observation rho (mm), gamma, phi (deg).
    pub obs: [f64; 3],
}

/// One episode, the columns of `hq-grid-episodes.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// The start's id.
    pub id: u64,
    /// Every period, the start first.
    pub periods: Vec<Period>,
    /// Why it ended.
    pub end: EndCause,
    /// The first period at whose end the ball moves.
    pub contact_step: Option<usize>,
    /// The ball's speed at contact (mm/s).
    pub push_speed: Option<f64>,
    /// Ball y at the first period past the goal line.
    pub y_past_line: Option<f64>,
    /// Ball y where its path crosses the goal line (interpolated).
    pub y_cross: Option<f64>,
    /// The plant's reward summed over the episode.
    pub ret: f64,
}

/// Runs one episode from `start`.
pub fn roll(start: &Start, actor: &Actor, opt: &Options) -> anyhow::Result<Episode> {
    let mut config = PlantConfig::kicking(opt.model);
    if let (TaskConfig::Kicking(k), Some(noise)) = (&mut config.task, opt.noise) {
        k.soccer.noise = noise;
    }
    let line = config.field.length / 2.0;
    let mut plant = Plant::new(config, opt.seed).context("plant configuration")?;
    plant
        .restart_kicking_at(pose_in_ours(start, opt.frame, line))
        .context("start pose")?;
    let mut controller = controller(actor, opt.seed)?;
    let mut e = Episode {
        id: start.id,
        periods: vec![period(&plant, opt.frame, line)],
        end: EndCause::Running,
        contact_step: None,
        push_speed: None,
        y_past_line: None,
        y_cross: None,
        ret: 0.0,
    };
    let mut prev_ball = world_ball(&plant);
    while e.periods.len() <= opt.max_steps {
        let o = *plant.output();
        let first = e.periods.len() == 1;
        let action = match (actor, &mut controller) {
            (Actor::Source { first: Some(a), .. }, _) if first => a.to_vec(),
            (Actor::Source { source, .. }, None) => {
                source_of(*source).action(&o.obs).as_slice().to_vec()
            }
            (_, Some(c)) if o.rolling => c.step_without_update(&o.obs, &o.rewards).to_vec(),
            (_, Some(c)) => c.step(&o.obs, &o.rewards, EpisodeEnd::None).to_vec(),
            (Actor::Policy(_), None) => unreachable!("a policy always has its controller"),
        };
        let o = *plant.step(&action);
        e.ret += o.rewards[0];
        let p = period(&plant, opt.frame, line);
        let step = e.periods.len();
        if e.contact_step.is_none() && p.ball_speed > 0.0 {
            e.contact_step = Some(step);
            e.push_speed = Some(p.ball_speed);
        }
        let ball = world_ball(&plant);
        if e.y_past_line.is_none() && ball[0] >= line {
            e.y_past_line = Some(p.ball[1]);
            if prev_ball[0] < line {
                let f = (line - prev_ball[0]) / (ball[0] - prev_ball[0]);
                let y = prev_ball[1] + f * (ball[1] - prev_ball[1]);
                e.y_cross = Some(if opt.frame == Frame::Authors { -y } else { y });
            }
        }
        prev_ball = ball;
        e.periods.push(p);
        if o.done {
            e.end = o.end;
            return Ok(e);
        }
    }
    bail!(
        "start {}: no end within {} periods",
        start.id,
        opt.max_steps
    )
}

fn source_of(name: SourceName) -> LinearSource {
    match name {
        SourceName::KickingHq => LinearSource::kicking_hq(),
        SourceName::KickingLq => LinearSource::kicking_lq(),
    }
}

/// The controller of a grid source or a policy (none for a continuous source).
fn controller(actor: &Actor, seed: u64) -> anyhow::Result<Option<Controller>> {
    match actor {
        Actor::Source {
            continuous: true, ..
        } => Ok(None),
        Actor::Source { source, first, .. } => {
            let quality = match source {
                SourceName::KickingHq => SourceQuality::High,
                SourceName::KickingLq => SourceQuality::Low,
            };
            let mut c = kicking(Scheme::SourceOnly, quality, Simulator::TwoD);
            c.source = Some(source_of(*source));
            if first.is_none() {
                // The authors' code opens every episode with each agent's first action.
                c.exploration.first_action = FirstAction::Fixed;
            }
            Ok(Some(Controller::new(c, seed)?))
        }
        Actor::Policy(bytes) => {
            let mut c = Controller::from_policy(bytes, seed).context("policy file")?;
            c.set_learning(false);
            Ok(Some(c))
        }
    }
}

fn pose_in_ours(s: &Start, frame: Frame, line: f64) -> Isometry2<f64> {
    let (x, y, th) = match frame {
        Frame::Ours => (s.x, s.y, s.theta),
        Frame::Authors => (line - s.x, -s.y, wrap_deg(s.theta + 180.0)),
    };
    Isometry2::new(Vector2::new(x, y), th.to_radians())
}

fn world_ball(p: &Plant) -> [f64; 2] {
    match p.world() {
        WorldView::Soccer { ball, .. } => [ball.x, ball.y],
        _ => unreachable!("the rollout plant is a kicking plant"),
    }
}

/// The plant's state now, in `frame`.
fn period(p: &Plant, frame: Frame, line: f64) -> Period {
    let WorldView::Soccer {
        robot,
        robot_velocity,
        ball,
        ball_velocity,
        ..
    } = p.world()
    else {
        unreachable!("the rollout plant is a kicking plant")
    };
    let th = wrap_deg(robot.rotation.angle().to_degrees());
    let (rx, ry) = (robot.translation.x, robot.translation.y);
    let (robot, ball) = match frame {
        Frame::Ours => ([rx, ry, th], [ball.x, ball.y]),
        Frame::Authors => (
            [line - rx, -ry, wrap_deg(th + 180.0)],
            [line - ball.x, -ball.y],
        ),
    };
    let [rho, gamma, phi, _] = p.output().obs;
    Period {
        robot,
        ball,
        velocity: robot_velocity,
        ball_speed: ball_velocity.norm(),
        obs: [rho, gamma, phi],
    }
}

/// Reads a CSV of starts: columns `x, y, theta` (mm, mm, deg) and an optional `id` (else the
/// row's index); other columns are ignored.
pub fn read_starts(path: &Path) -> anyhow::Result<Vec<Start>> {
    let mut r = csv::Reader::from_path(path).with_context(|| format!("{}", path.display()))?;
    let headers = r.headers()?.clone();
    let col = |name: &str| headers.iter().position(|h| h.trim() == name);
    let (Some(cx), Some(cy), Some(ct)) = (col("x"), col("y"), col("theta")) else {
        bail!("{}: needs the columns x, y, theta", path.display());
    };
    let cid = col("id");
    let mut starts = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), i + 1))?;
        let num = |c: usize, name: &str| -> anyhow::Result<f64> {
            let text = rec.get(c).unwrap_or("").trim();
            let v: f64 = text
                .parse()
                .with_context(|| format!("{}: row {}: {name} = {text:?}", path.display(), i + 1))?;
            if !v.is_finite() {
                bail!("{}: row {}: {name} is not finite", path.display(), i + 1);
            }
            Ok(v)
        };
        let id = match cid {
            Some(c) => {
                let text = rec.get(c).unwrap_or("").trim();
                text.parse().with_context(|| {
                    format!(
                        "{}: row {}: id = {text:?} is not a whole number",
                        path.display(),
                        i + 1
                    )
                })?
            }
            None => i as u64,
        };
        starts.push(Start {
            id,
            x: num(cx, "x")?,
            y: num(cy, "y")?,
            theta: num(ct, "theta")?,
        });
    }
    if starts.is_empty() {
        bail!("{}: no starts", path.display());
    }
    Ok(starts)
}

/// Arguments of `naodrl rollout`.
#[derive(Debug, Clone, clap::Args)]
pub struct RolloutArgs {
    /// CSV of start poses (columns x, y, theta and an optional id).
    #[arg(long)]
    pub starts: PathBuf,
    /// The frame of the starts and of the rows written.
    #[arg(long, value_enum, default_value = "ours")]
    pub frame: Frame,
    /// A source of knowledge to run (or --policy).
    #[arg(long, value_enum, conflicts_with = "policy")]
    pub source: Option<SourceName>,
    /// The source's continuous velocity (default: snapped to the learners' action grid).
    #[arg(long, requires = "source")]
    pub continuous: bool,
    /// The first command of each episode, `vx,vy,vtheta` (default: the source's, or each
    /// agent's first action on the grid).
    #[arg(long, value_delimiter = ',', num_args = 3, requires = "source")]
    pub first_command: Option<Vec<f64>>,
    /// A policy file to run greedily.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// The plant's reading: authors-2d or eq2.
    #[arg(long, default_value = "authors-2d")]
    pub model: String,
    /// The NOISE level; 0 turns every noise off (default: the model's, 0.01).
    #[arg(long)]
    pub noise: Option<f64>,
    /// Seed of the plant's and the controller's generators (each start from this seed).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory: trajectories.csv and episodes.csv.
    #[arg(long)]
    pub out: PathBuf,
}

/// `naodrl rollout`: every start, one episode each, written to `trajectories.csv` and
/// `episodes.csv` in `--out`.
pub fn rollout(args: &RolloutArgs) -> anyhow::Result<()> {
    let model =
        fmi2::items::parse(&KickModel::ALL, "--model", &args.model).map_err(anyhow::Error::msg)?;
    if let Some(n) = args.noise.filter(|n| !(n.is_finite() && *n >= 0.0)) {
        bail!(
            "--noise {}: a NOISE level is finite and not negative",
            Shortest(n)
        );
    }
    let actor = match (&args.source, &args.policy) {
        (Some(source), None) => Actor::Source {
            source: *source,
            continuous: args.continuous,
            first: args.first_command.as_ref().map(|v| [v[0], v[1], v[2]]),
        },
        (None, Some(path)) => Actor::Policy(
            std::fs::read(path).with_context(|| format!("policy {}", path.display()))?,
        ),
        _ => bail!("give one of --source and --policy"),
    };
    let starts = read_starts(&args.starts)?;
    let opt = Options {
        model,
        noise: args.noise,
        seed: args.seed,
        frame: args.frame,
        max_steps: 1000,
    };
    let episodes = starts
        .iter()
        .map(|s| roll(s, &actor, &opt))
        .collect::<anyhow::Result<Vec<_>>>()?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("{}", args.out.display()))?;
    write_trajectories(&args.out.join("trajectories.csv"), &episodes)?;
    write_episodes(&args.out.join("episodes.csv"), &episodes)?;
    let goals = episodes.iter().filter(|e| e.end == EndCause::Goal).count();
    println!(
        "{} episodes, {goals} goals: {}",
        episodes.len(),
        args.out.display()
    );
    Ok(())
}

/// A number as the shortest text that reads back exactly (NaN for none).
fn num(x: Option<f64>) -> String {
    x.map_or_else(|| "NaN".into(), |v| format!("{v:?}"))
}

fn write_trajectories(path: &Path, episodes: &[Episode]) -> anyhow::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "id,step,rx,ry,rth,bx,by,vx,vy,vth,vb,rho,gamma,phi")?;
    for e in episodes {
        for (k, p) in e.periods.iter().enumerate() {
            let cells: Vec<String> = p
                .robot
                .iter()
                .chain(&p.ball)
                .chain(&p.velocity)
                .chain(std::iter::once(&p.ball_speed))
                .chain(&p.obs)
                .map(|v| num(Some(*v)))
                .collect();
            writeln!(w, "{},{k},{}", e.id, cells.join(","))?;
        }
    }
    Ok(w.flush()?)
}

fn write_episodes(path: &Path, episodes: &[Episode]) -> anyhow::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        w,
        "id,goal,end,steps,contact_step,push_speed,y_past_line,y_cross,ball_x,ball_y,\
         robot_x,robot_y,robot_theta,return"
    )?;
    for e in episodes {
        let last = e.periods.last().expect("the start period");
        let goal = e.end == EndCause::Goal;
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            e.id,
            u8::from(goal),
            e.end.name(),
            e.periods.len() - 1,
            e.contact_step
                .map_or_else(|| "NaN".into(), |k| k.to_string()),
            num(e.push_speed),
            num(e.y_past_line.filter(|_| goal)),
            num(e.y_cross.filter(|_| goal)),
            num(Some(last.ball[0])),
            num(Some(last.ball[1])),
            num(Some(last.robot[0])),
            num(Some(last.robot[1])),
            num(Some(last.robot[2])),
            num(Some(e.ret)),
        )?;
    }
    Ok(w.flush()?)
}
