//! What touches: the carpet, the ball, the feet and the shins, in rapier3d.
//!
//! The rapier world is a cache of one control period, never state: it is built from the
//! serialized [`Ball3d`] and [`Gait`] at a period's start and read back at its end, so a
//! snapshot holds the whole world and a restored plant continues bit for bit. rapier runs in
//! metres and f32 with its `enhanced-determinism` feature; the plant keeps mm and f64.

use gait::{Frame, Side};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder,
    RigidBodyHandle,
};
use serde::{Deserialize, Serialize};

use super::ball::{Ball3d, BallParams};
use super::BodyParams;

/// A part of the robot that can touch the ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Part {
    /// The left foot.
    LeftFoot,
    /// The right foot.
    RightFoot,
    /// The left shin.
    LeftShin,
    /// The right shin.
    RightShin,
}

impl Part {
    const ALL: [Part; 4] = [
        Part::LeftFoot,
        Part::RightFoot,
        Part::LeftShin,
        Part::RightShin,
    ];

    fn side(self) -> Side {
        match self {
            Part::LeftFoot | Part::LeftShin => Side::Left,
            Part::RightFoot | Part::RightShin => Side::Right,
        }
    }
}

const MM: f64 = 1e-3;

fn vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

fn pose(p: &Isometry3<f64>) -> Pose {
    let q = p.rotation.quaternion();
    let t = p.translation.vector * MM;
    Pose::from_parts(
        vector(&t),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}

fn back(v: Vector) -> Vector3<f64> {
    Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

/// Where a part of the robot is, and how fast it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PartPose {
    /// The collider's centre, field frame, mm.
    pub pose: Isometry3<f64>,
    /// A shin's half-length (mm); 0 for a foot.
    pub half_length: f64,
    /// The radius of a sphere about the centre that holds the part (mm).
    pub bound: f64,
    /// The part's speed, mm/s.
    pub speed: f64,
}

/// The four parts of the body `f` (feet, then shins, as [`Part::ALL`]).
pub(crate) fn parts_of(f: &Frame, b: &BodyParams) -> [PartPose; 4] {
    Part::ALL.map(|part| {
        let side = part.side().index();
        let speed = f.foot_velocities[side].norm();
        match part {
            Part::LeftFoot | Part::RightFoot => PartPose {
                // The sole's centre lies under the box's centre; the box sits on the sole.
                pose: f.feet[side] * Isometry3::translation(0.0, 0.0, b.foot_size[2] / 2.0),
                half_length: 0.0,
                bound: Vector3::from(b.foot_size).norm() / 2.0,
                speed,
            },
            Part::LeftShin | Part::RightShin => {
                let (a, k) = (f.ankles[side], f.knees[side]);
                let axis = k - a;
                let rot = UnitQuaternion::rotation_between(&Vector3::z(), &axis)
                    .unwrap_or_else(UnitQuaternion::identity);
                PartPose {
                    pose: Isometry3::from_parts(((a.coords + k.coords) / 2.0).into(), rot),
                    half_length: axis.norm() / 2.0,
                    bound: axis.norm() / 2.0 + b.shin_radius,
                    speed,
                }
            }
        }
    })
}

/// A touch of the ball in one physics step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Touch {
    /// Which part touched it.
    pub part: Part,
    /// The part's speed at the touch (mm/s), from the gait's analytic foot velocity.
    pub part_speed: f64,
    /// The ball's velocity after the step (mm/s).
    pub ball_velocity: Vector3<f64>,
}

/// One control period's rapier world.
pub(crate) struct Scene {
    world: PhysicsWorld,
    ball: RigidBodyHandle,
    ball_collider: ColliderHandle,
    parts: [(Part, RigidBodyHandle, ColliderHandle); 4],
}

impl Scene {
    /// The carpet, `ball` and the robot's `parts` ([`parts_of`]).
    pub fn new(
        ball: &Ball3d,
        parts: &[PartPose; 4],
        bp: &BallParams,
        b: &BodyParams,
        dt: f64,
    ) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.80665);
        world.integration_parameters.dt = dt as f32;
        // The carpet: a slab whose top face is z = 0, wider than any field.
        world.insert(
            RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.5)),
            ColliderBuilder::cuboid(20.0, 20.0, 0.5)
                .friction(bp.carpet_friction as f32)
                .restitution(bp.carpet_restitution as f32),
        );
        let q = ball.orientation();
        let body = RigidBodyBuilder::dynamic()
            .pose(pose(&Isometry3::from_parts(ball.pos.coords.into(), q)))
            .linvel(vector(&(ball.vel * MM)))
            .angvel(vector(&ball.spin))
            .can_sleep(false);
        let r = (bp.radius * MM) as f32;
        let collider = ColliderBuilder::ball(r)
            .mass(bp.mass as f32)
            .friction(bp.carpet_friction as f32)
            .restitution(0.0)
            .restitution_combine_rule(CoefficientCombineRule::Max);
        let (ball, ball_collider) = world.insert(body, collider);
        let parts = std::array::from_fn(|i| {
            let (part, at) = (Part::ALL[i], parts[i]);
            let shape = match part {
                Part::LeftFoot | Part::RightFoot => {
                    let [x, y, z] = b.foot_size.map(|s| (s * MM / 2.0) as f32);
                    ColliderBuilder::cuboid(x, y, z)
                }
                Part::LeftShin | Part::RightShin => ColliderBuilder::capsule_z(
                    (at.half_length * MM) as f32,
                    (b.shin_radius * MM) as f32,
                ),
            };
            let body = RigidBodyBuilder::kinematic_position_based().pose(pose(&at.pose));
            let collider = shape
                .friction(b.foot_friction as f32)
                .restitution(b.foot_restitution as f32)
                .restitution_combine_rule(CoefficientCombineRule::Max);
            let (h, c) = world.insert(body, collider);
            (part, h, c)
        });
        Self {
            world,
            ball,
            ball_collider,
            parts,
        }
    }

    /// One physics step with the robot's parts moving to `parts` (where the gait has them
    /// at the step's end); the first part touching the ball after it, if any.
    pub fn step(&mut self, parts: &[PartPose; 4]) -> Option<Touch> {
        for ((_, h, _), at) in self.parts.iter().zip(parts) {
            self.world.bodies[*h].set_next_kinematic_position(pose(&at.pose));
        }
        self.world.step();
        let velocity = self.ball_state_velocity();
        self.parts
            .iter()
            .zip(parts)
            .find_map(|(&(part, _, c), at)| {
                let touching = self
                    .world
                    .narrow_phase
                    .contact_pair(self.ball_collider, c)
                    .is_some_and(|pair| {
                        pair.has_any_active_contact() && pair.total_impulse_magnitude() > 0.0
                    });
                touching.then_some(Touch {
                    part,
                    part_speed: at.speed,
                    ball_velocity: velocity,
                })
            })
    }

    fn ball_state_velocity(&self) -> Vector3<f64> {
        back(self.world.bodies[self.ball].linvel()) / MM
    }

    /// The ball as rapier has it, in the plant's units.
    pub fn ball(&self) -> Ball3d {
        let body = &self.world.bodies[self.ball];
        let t = back(body.translation()) / MM;
        let r = body.rotation();
        Ball3d {
            pos: Point3::from(t),
            rot: [r.x, r.y, r.z, r.w].map(f64::from),
            vel: back(body.linvel()) / MM,
            spin: back(body.angvel()),
        }
    }

    /// Replaces the ball's velocities (after the carpet's rolling resistance).
    pub fn set_ball_velocity(&mut self, ball: &Ball3d) {
        let body = &mut self.world.bodies[self.ball];
        body.set_linvel(vector(&(ball.vel * MM)), true);
        body.set_angvel(vector(&ball.spin), true);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1.0 / 240.0;

    /// Feet and shins parked far from the ball, except the left foot at `foot`.
    fn parts(foot: Isometry3<f64>, speed: f64) -> [PartPose; 4] {
        let far = |y: f64| PartPose {
            pose: Isometry3::translation(-5000.0, y, 500.0),
            half_length: 50.0,
            bound: 90.0,
            speed: 0.0,
        };
        let mut p = [far(0.0), far(500.0), far(1000.0), far(1500.0)];
        p[0] = PartPose {
            pose: foot,
            half_length: 0.0,
            bound: 90.0,
            speed,
        };
        p
    }

    /// Steps `scene` with its parts fixed and the carpet's resistance until the ball rests.
    fn roll(scene: &mut Scene, parts: &[PartPose; 4], bp: &BallParams) -> (Ball3d, f64) {
        let mut t = 0.0;
        loop {
            scene.step(parts);
            let mut ball = scene.ball();
            if ball.on_carpet(bp) {
                ball.resist(DT, bp);
                scene.set_ball_velocity(&ball);
            }
            t += DT;
            if ball.at_rest_on(bp) || t > 20.0 {
                return (ball, t);
            }
        }
    }

    #[test]
    fn a_free_ball_rolls_the_analytic_distance() {
        let (bp, b) = (BallParams::default(), BodyParams::default());
        for v in [500.0, 1000.0, 1440.0] {
            let mut ball = Ball3d::at_rest(0.0, 0.0, &bp);
            ball.vel = Vector3::new(v, 0.0, 0.0);
            ball.spin = Vector3::new(0.0, v / bp.radius, 0.0);
            let parts = parts(Isometry3::translation(-5000.0, -500.0, 15.0), 0.0);
            let mut scene = Scene::new(&ball, &parts, &bp, &b, DT);
            let (end, t) = roll(&mut scene, &parts, &bp);
            let d = end.pos.x;
            let want = bp.roll_distance(v);
            assert!(
                (d - want).abs() < 0.02 * want,
                "v {v}: {d} mm against {want}"
            );
            assert!((t - v / bp.roll_decel).abs() < 0.1, "v {v}: {t} s");
            assert!(end.pos.y.abs() < 1.0 && (end.pos.z - bp.radius).abs() < 1.0);
        }
    }

    /// The ball's speed after a foot box sliding at `speed` mm/s along +x hits it.
    fn push_speed(speed: f64, b: &BodyParams) -> f64 {
        let bp = BallParams::default();
        let ball = Ball3d::at_rest(0.0, 0.0, &bp);
        let half = b.foot_size[0] / 2.0;
        let mut x = -bp.radius - half - 5.0;
        let at = |x: f64| Isometry3::translation(x, 0.0, b.foot_size[2] / 2.0);
        let mut scene = Scene::new(&ball, &parts(at(x), speed), &bp, b, DT);
        let mut best: f64 = 0.0;
        for _ in 0..48 {
            x += speed * DT;
            scene.step(&parts(at(x), speed));
            best = best.max(scene.ball().vel.xy().norm());
        }
        best
    }

    #[test]
    fn a_foot_at_a_known_speed_gives_the_calibrated_ball_speed() {
        let b = BodyParams::default();
        let ratios: Vec<f64> = [200.0, 400.0, 600.0]
            .iter()
            .map(|&v| push_speed(v, &b) / v)
            .collect();
        for r in &ratios {
            assert!((r - ratios[0]).abs() < 0.05 * ratios[0], "{ratios:?}");
        }
        // A kinematic foot is a wall of infinite mass: the ball leaves at most at (1 + e) v,
        // less since the box's top edge meets the ball below its centre.
        assert!(ratios[0] <= 1.0 + b.foot_restitution + 0.05, "{ratios:?}");
        assert!(ratios[0] > 1.0, "{ratios:?}");
        let soft = BodyParams {
            foot_restitution: 0.0,
            ..b
        };
        assert!(push_speed(400.0, &soft) < push_speed(400.0, &b) * 0.8);
    }
}
