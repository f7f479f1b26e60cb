//! What the body looks like now: the CoM, the torso, the feet and the legs, from the phase's
//! closed forms. [`Gait::frame`] computes all of it at once (the swing foot and the heading
//! once); the getters compute only what they return.

use nalgebra::{
    Isometry2, Isometry3, Point2, Point3, Translation2, Translation3, UnitComplex, UnitQuaternion,
    Vector2, Vector3,
};

use super::{Gait, Mode};
use crate::ik;
use crate::lipm::Motion;
use crate::steps::Side;
use crate::swing::{planted, swing, SwingState};

/// The body at one instant, field frame, mm, mm/s, rad; arrays are `[left, right]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// [`Gait::pose`].
    pub pose: Isometry2<f64>,
    /// [`Gait::velocity`].
    pub velocity: [f64; 3],
    /// [`Gait::com`].
    pub com: Point3<f64>,
    /// [`Gait::com_velocity`].
    pub com_velocity: Vector3<f64>,
    /// [`Gait::zmp`].
    pub zmp: Point2<f64>,
    /// [`Gait::torso`].
    pub torso: Isometry3<f64>,
    /// [`Gait::hip`] of each leg.
    pub hips: [Point3<f64>; 2],
    /// [`Gait::knee`] of each leg.
    pub knees: [Point3<f64>; 2],
    /// [`Gait::ankle`] of each leg.
    pub ankles: [Point3<f64>; 2],
    /// [`Gait::foot`] of each leg.
    pub feet: [Isometry3<f64>; 2],
    /// [`Gait::foot_velocity`] of each leg.
    pub foot_velocities: [Vector3<f64>; 2],
    /// [`Gait::foot_yaw_rate`] of each leg.
    pub foot_yaw_rates: [f64; 2],
}

/// The pieces every query starts from.
struct Kinematics {
    com: Motion,
    /// The swing foot's state, if one swings (its side is the support's other).
    swing: Option<SwingState>,
    yaw: UnitComplex<f64>,
    yaw_rate: f64,
}

fn level(yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
}

impl Gait {
    /// The swing foot's state, while one swings.
    fn swinging(&self) -> Option<SwingState> {
        (self.mode == Mode::Walking).then(|| {
            let from = &self.feet[self.support.other().index()];
            swing(from, &self.landing, self.lift, self.duration, self.phase())
        })
    }

    /// The swing foot's state if `side` swings.
    fn swinging_side(&self, side: Side) -> Option<SwingState> {
        if side == self.support {
            None
        } else {
            self.swinging()
        }
    }

    fn kinematics(&self) -> Kinematics {
        let swing = self.swinging();
        let support = self.feet[self.support.index()].rotation;
        let (other, rate) = match &swing {
            Some(s) => (s.yaw, s.yaw_rate),
            None => (self.feet[self.support.other().index()].rotation, 0.0),
        };
        Kinematics {
            com: self.motion(),
            swing,
            // The torso's heading is halfway between the feet's.
            yaw: support * UnitComplex::new(0.5 * support.angle_to(&other)),
            yaw_rate: 0.5 * rate,
        }
    }

    fn hip_at(&self, k: &Kinematics, side: Side) -> Point3<f64> {
        let s = k.yaw * Vector2::new(0.0, side.sign() * self.body.hip_offset_y);
        let m = k.com.pos;
        Point3::new(m.x + s.x, m.y + s.y, self.body.hip_height)
    }

    fn foot_at(&self, k: &Kinematics, side: Side) -> Isometry3<f64> {
        match (&k.swing, side == self.support) {
            (Some(s), false) => s.pose(),
            _ => planted(&self.feet[side.index()]),
        }
    }

    fn ankle_of(&self, foot: &Isometry3<f64>) -> Point3<f64> {
        foot * Point3::new(-self.body.sole_forward, 0.0, self.body.foot_height)
    }

    fn knee_of(&self, k: &Kinematics, hip: &Point3<f64>, ankle: &Point3<f64>) -> Point3<f64> {
        let f = k.yaw * Vector2::x();
        let forward = Vector3::new(f.x, f.y, 0.0);
        ik::knee(hip, ankle, &forward, self.body.thigh, self.body.tibia)
    }

    /// The whole body now, each piece computed once: what a physics step reads.
    pub fn frame(&self) -> Frame {
        let k = self.kinematics();
        let sides = [Side::Left, Side::Right];
        let feet = sides.map(|s| self.foot_at(&k, s));
        let hips = sides.map(|s| self.hip_at(&k, s));
        let ankles = [self.ankle_of(&feet[0]), self.ankle_of(&feet[1])];
        let knees = [0, 1].map(|i| self.knee_of(&k, &hips[i], &ankles[i]));
        let swinging = |s: Side| k.swing.as_ref().filter(|_| s != self.support);
        Frame {
            pose: Isometry2::from_parts(Translation2::from(k.com.pos), k.yaw),
            velocity: self.velocity_of(&k),
            com: self.com_of(&k.com),
            com_velocity: Vector3::new(k.com.vel.x, k.com.vel.y, 0.0),
            zmp: self.zmp_of(&k.com),
            torso: self.torso_of(&k),
            hips,
            knees,
            ankles,
            feet,
            foot_velocities: sides.map(|s| swinging(s).map_or(Vector3::zeros(), |w| w.vel)),
            foot_yaw_rates: sides.map(|s| swinging(s).map_or(0.0, |w| w.yaw_rate)),
        }
    }

    fn velocity_of(&self, k: &Kinematics) -> [f64; 3] {
        let v = k.yaw.inverse() * k.com.vel;
        [v.x, v.y, k.yaw_rate]
    }

    fn com_of(&self, m: &Motion) -> Point3<f64> {
        Point3::new(m.pos.x, m.pos.y, self.body.pendulum_height)
    }

    fn zmp_of(&self, m: &Motion) -> Point2<f64> {
        Point2::from(match self.mode {
            Mode::Standing => m.pos,
            Mode::Starting | Mode::Walking => self.pivot,
            Mode::Stopping => m.pos - m.acc * (self.tc * self.tc),
        })
    }

    fn torso_of(&self, k: &Kinematics) -> Isometry3<f64> {
        let z = self.body.hip_height + self.body.hip_offset_z;
        let m = k.com.pos;
        Isometry3::from_parts(Translation3::new(m.x, m.y, z), level(k.yaw.angle()))
    }

    /// The body (the torso's ground projection, at the CoM) in the field frame: position mm,
    /// heading halfway between the feet's.
    pub fn pose(&self) -> Isometry2<f64> {
        let k = self.kinematics();
        Isometry2::from_parts(Translation2::from(k.com.pos), k.yaw)
    }

    /// The executed body velocity in the body frame: `[vx mm/s, vy mm/s, vtheta rad/s]` (the
    /// CoM's, so it sways; [`Gait::request`] gives the mean).
    pub fn velocity(&self) -> [f64; 3] {
        self.velocity_of(&self.kinematics())
    }

    /// The CoM, mm (at the pendulum height).
    pub fn com(&self) -> Point3<f64> {
        self.com_of(&self.motion())
    }

    /// The CoM's velocity, mm/s (horizontal: the pendulum keeps its height).
    pub fn com_velocity(&self) -> Vector3<f64> {
        let v = self.motion().vel;
        Vector3::new(v.x, v.y, 0.0)
    }

    /// The zero moment point on the ground, mm: the pendulum's pivot in single support and
    /// in the start, `x - Tc^2 x''` in the stop, the CoM when standing.
    pub fn zmp(&self) -> Point2<f64> {
        self.zmp_of(&self.motion())
    }

    /// NAO's torso frame: upright, at the body's heading, `hip_offset_z` above the hips, which
    /// sit `hip_height` above the ground under the CoM.
    pub fn torso(&self) -> Isometry3<f64> {
        self.torso_of(&self.kinematics())
    }

    /// A hip joint: `hip_offset_y` to its side of the body, at `hip_height`.
    pub fn hip(&self, side: Side) -> Point3<f64> {
        self.hip_at(&self.kinematics(), side)
    }

    /// The sole centre's pose (`z = 0` when planted, level), mm.
    pub fn foot(&self, side: Side) -> Isometry3<f64> {
        match self.swinging_side(side) {
            Some(s) => s.pose(),
            None => planted(&self.feet[side.index()]),
        }
    }

    /// The sole centre's velocity, mm/s (0 when planted), from the path's derivative.
    pub fn foot_velocity(&self, side: Side) -> Vector3<f64> {
        self.swinging_side(side).map_or(Vector3::zeros(), |s| s.vel)
    }

    /// The foot's yaw rate, rad/s (0 when planted).
    pub fn foot_yaw_rate(&self, side: Side) -> f64 {
        self.swinging_side(side).map_or(0.0, |s| s.yaw_rate)
    }

    /// The ankle joint: `sole_forward` behind the sole centre, `foot_height` above it.
    pub fn ankle(&self, side: Side) -> Point3<f64> {
        self.ankle_of(&self.foot(side))
    }

    /// The knee, from the hip and the ankle by two-link inverse kinematics, bent forward.
    pub fn knee(&self, side: Side) -> Point3<f64> {
        let k = self.kinematics();
        let ankle = self.ankle_of(&self.foot_at(&k, side));
        self.knee_of(&k, &self.hip_at(&k, side), &ankle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GaitParams;

    /// The frame holds what the getters return, bit for bit.
    #[test]
    fn frame_agrees_with_the_getters() {
        let p = GaitParams::default();
        let mut g = Gait::standing(Isometry2::new(Vector2::new(5.0, -7.0), 2.0), &p);
        g.set_target([100.0, -60.0, 0.6]);
        for i in 0..1000 {
            if i == 400 {
                g.set_target([0.0; 3]);
            }
            g.advance(0.005, &p);
            let f = g.frame();
            assert_eq!(f.pose, g.pose());
            assert_eq!(f.velocity, g.velocity());
            assert_eq!(
                (f.com, f.com_velocity, f.zmp),
                (g.com(), g.com_velocity(), g.zmp())
            );
            assert_eq!(f.torso, g.torso());
            for (i, s) in [Side::Left, Side::Right].into_iter().enumerate() {
                assert_eq!(
                    (f.hips[i], f.knees[i], f.ankles[i]),
                    (g.hip(s), g.knee(s), g.ankle(s))
                );
                assert_eq!(f.feet[i], g.foot(s));
                assert_eq!(f.foot_velocities[i], g.foot_velocity(s));
                assert_eq!(f.foot_yaw_rates[i], g.foot_yaw_rate(s));
            }
        }
        assert!(g.is_standing());
    }
}
