//! The head, its two cameras, and the robot's ball model: what the learners observe comes
//! from here, not from the truth.

use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::config::{check_ranges, ConfigError};

/// The head and the cameras of a NAO V5 (the robot of the paper's time), and the noise of
/// a ball seen through them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraParams {
    /// Field of view `[horizontal, vertical]` in deg. Aldebaran, "Video camera" (NAOqi 2.1,
    /// V4/V5, MT9M114): 60.9 x 47.6.
    pub fov: [f64; 2],
    /// Image width in pixels: 640 (the resolution SPL teams run the upper camera at).
    pub width_px: f64,
    /// The smallest ball, in pixels across, that the detector finds: 8. With 640 px over
    /// 60.9 deg a 100 mm ball is 8 px wide at 7.5 m.
    pub min_ball_px: f64,
    /// Frames per second: 30 (NAO's cameras at 640x480).
    pub frame_rate: f64,
    /// HeadYaw joint (torso frame) above the torso origin, mm. Aldebaran links: NeckOffsetZ
    /// 126.5.
    pub neck_height: f64,
    /// Top camera `[x, z]` from the HeadPitch joint, mm, and its pitch (deg, down). Aldebaran
    /// V4/V5 and B-Human V6: (58.71, 63.64), 1.2.
    pub top_camera: [f64; 3],
    /// Bottom camera likewise: (50.71, 17.74), 39.7.
    pub bottom_camera: [f64; 3],
    /// HeadYaw limit in deg: +-119.5 (Aldebaran joints, V4/V5; B-Human's V6 headLimits.cfg).
    pub yaw_limit: f64,
    /// Head joint speeds `[yaw, pitch]` in deg/s: the motors' no-load speeds, 473.7 and 412.2
    /// (Aldebaran motors page; SimRobot's V6 model uses 474 and 412).
    pub head_speed: [f64; 2],
    /// Ball bearing noise sigma in deg (B-Human's perception while walking, as the 2D
    /// plant's realism model: 3.4).
    pub bearing_sigma: f64,
    /// Ball distance noise sigma in mm at 300 mm and at 1000 mm (B-Human: 10 and 50), linear
    /// in the distance between and beyond, never below the first: the error grows with
    /// distance as a ground-plane projection's does.
    pub distance_sigma: [f64; 2],
    /// The ball model's filter gains `[position, velocity]` per frame (an alpha-beta filter):
    /// 0.5, 0.2.
    pub filter_gains: [f64; 2],
    /// After this long unseen (s), the head scans for the ball instead of looking where the
    /// model has it: 1.
    pub search_after: f64,
}

impl Default for CameraParams {
    fn default() -> Self {
        Self {
            fov: [60.9, 47.6],
            width_px: 640.0,
            min_ball_px: 8.0,
            frame_rate: 30.0,
            neck_height: 126.5,
            top_camera: [58.71, 63.64, 1.2],
            bottom_camera: [50.71, 17.74, 39.7],
            yaw_limit: 119.5,
            head_speed: [473.7, 412.2],
            bearing_sigma: 3.4,
            distance_sigma: [10.0, 50.0],
            filter_gains: [0.5, 0.2],
            search_after: 1.0,
        }
    }
}

/// HeadPitch limits (deg, positive down) against |HeadYaw|: Aldebaran's "H25 - Joints"
/// anti-collision table (identical in B-Human's V6 headLimits.cfg), `(|yaw|, min, max)`.
const PITCH_LIMITS: [(f64, f64, f64); 6] = [
    (0.0, -38.5, 29.5),
    (27.85, -38.5, 24.2),
    (43.3, -31.4, 21.2),
    (62.5, -24.6, 17.2),
    (87.5, -18.9, 11.5),
    (119.5, -25.7, 18.9),
];

/// The HeadPitch range `[min, max]` (deg) at `yaw` (deg), interpolated in the table.
pub fn pitch_range(yaw: f64) -> [f64; 2] {
    let y = yaw.abs().min(PITCH_LIMITS[5].0);
    let i = PITCH_LIMITS
        .windows(2)
        .position(|w| y <= w[1].0)
        .unwrap_or(4);
    let (a, b) = (PITCH_LIMITS[i], PITCH_LIMITS[i + 1]);
    let t = (y - a.0) / (b.0 - a.0);
    [a.1 + t * (b.1 - a.1), a.2 + t * (b.2 - a.2)]
}

impl CameraParams {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        check_ranges(&[
            ("nao3d.camera.fov", self.fov[0], 1.0, 179.0),
            ("nao3d.camera.fov", self.fov[1], 1.0, 179.0),
            ("nao3d.camera.width_px", self.width_px, 1.0, 1e5),
            ("nao3d.camera.min_ball_px", self.min_ball_px, 0.01, 1e4),
            ("nao3d.camera.frame_rate", self.frame_rate, 0.1, 1000.0),
            ("nao3d.camera.neck_height", self.neck_height, 0.0, 1000.0),
            ("nao3d.camera.yaw_limit", self.yaw_limit, 0.0, 180.0),
            ("nao3d.camera.head_speed", self.head_speed[0], 0.0, 1e4),
            ("nao3d.camera.head_speed", self.head_speed[1], 0.0, 1e4),
            ("nao3d.camera.bearing_sigma", self.bearing_sigma, 0.0, 90.0),
            (
                "nao3d.camera.distance_sigma",
                self.distance_sigma[0],
                0.0,
                1e4,
            ),
            (
                "nao3d.camera.distance_sigma",
                self.distance_sigma[1],
                0.0,
                1e4,
            ),
            ("nao3d.camera.filter_gains", self.filter_gains[0], 0.0, 1.0),
            ("nao3d.camera.filter_gains", self.filter_gains[1], 0.0, 1.0),
            ("nao3d.camera.search_after", self.search_after, 0.0, 1e4),
        ])?;
        for c in [self.top_camera, self.bottom_camera] {
            check_ranges(&[
                ("nao3d.camera.top/bottom_camera", c[0], -500.0, 500.0),
                ("nao3d.camera.top/bottom_camera", c[1], -500.0, 500.0),
                ("nao3d.camera.top/bottom_camera", c[2], -90.0, 90.0),
            ])?;
        }
        Ok(())
    }

    /// The farthest a ball of `radius` mm is detected, mm.
    pub fn max_range(&self, radius: f64) -> f64 {
        let rad_per_px = (self.fov[0] / self.width_px).to_radians();
        radius / (0.5 * self.min_ball_px * rad_per_px).tan()
    }

    fn distance_sigma(&self, d: f64) -> f64 {
        let [near, far] = self.distance_sigma;
        (near + (far - near) / 700.0 * (d - 300.0)).max(near)
    }

    /// The pose of the camera `[x, z, pitch]` on a head at `head` on `torso`.
    fn camera_pose(&self, torso: &Isometry3<f64>, head: &Head, cam: [f64; 3]) -> Isometry3<f64> {
        let neck = Translation3::new(0.0, 0.0, self.neck_height);
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), head.yaw.to_radians());
        let pitch = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), head.pitch.to_radians());
        let mount = Isometry3::from_parts(
            Translation3::new(cam[0], 0.0, cam[1]),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), cam[2].to_radians()),
        );
        torso * neck * Isometry3::from_parts(Translation3::identity(), yaw * pitch) * mount
    }

    /// Whether a ball of `radius` at `ball` lies in the view of either camera.
    pub fn sees(
        &self,
        torso: &Isometry3<f64>,
        head: &Head,
        ball: &Point3<f64>,
        radius: f64,
    ) -> bool {
        let [h, v] = self.fov.map(|a| (a / 2.0).to_radians());
        let range = self.max_range(radius);
        [self.top_camera, self.bottom_camera].iter().any(|&cam| {
            let local = self
                .camera_pose(torso, head, cam)
                .inverse_transform_point(ball);
            local.x > 0.0
                && local.coords.norm() <= range
                && local.y.atan2(local.x).abs() <= h
                && local.z.atan2(local.x).abs() <= v
        })
    }
}

/// The head's joint angles in deg (pitch positive down).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Head {
    /// HeadYaw, deg (positive left).
    pub yaw: f64,
    /// HeadPitch, deg (positive down).
    pub pitch: f64,
}

impl Head {
    /// Moves towards `target` by at most the joint speeds over `dt`, inside the limits.
    fn move_to(&mut self, target: Head, dt: f64, p: &CameraParams) {
        let step =
            |from: f64, to: f64, speed: f64| from + (to - from).clamp(-speed * dt, speed * dt);
        let yaw = target.yaw.clamp(-p.yaw_limit, p.yaw_limit);
        self.yaw = step(self.yaw, yaw, p.head_speed[0]);
        let [lo, hi] = pitch_range(self.yaw);
        self.pitch = step(self.pitch, target.pitch.clamp(lo, hi), p.head_speed[1]).clamp(lo, hi);
    }
}

/// The robot's estimate of the ball: where it was last seen, filtered, and how old that is.
/// Kept in the field frame (the robot's self-localisation is taken as exact; only the ball
/// is perceived).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BallModel {
    /// Estimated ball centre on the carpet, mm.
    pub pos: Point2<f64>,
    /// Estimated ball velocity, mm/s.
    pub vel: Vector2<f64>,
    /// Seconds since the ball was last seen.
    pub age: f64,
    /// The last camera frame saw the ball.
    pub seen: bool,
    /// Seconds until the next camera frame.
    pub next_frame: f64,
    /// Where the head is turning to, chosen at each camera frame.
    pub look: Head,
}

impl BallModel {
    /// A model that starts from the ball's true place (the robot has seen it before the
    /// episode starts).
    pub fn knowing(ball: Point2<f64>) -> Self {
        Self {
            pos: ball,
            vel: Vector2::zeros(),
            age: 0.0,
            seen: true,
            next_frame: 0.0,
            look: Head::default(),
        }
    }

    /// Advances the model by `dt`: the head turns towards the ball model (or scans), the
    /// estimate rolls on at the carpet's deceleration, and each camera frame that falls in
    /// `dt` looks for the ball and corrects the estimate.
    #[allow(clippy::too_many_arguments)]
    pub fn advance<R: Rng>(
        &mut self,
        head: &mut Head,
        torso: &Isometry3<f64>,
        ball: &Point3<f64>,
        radius: f64,
        decel: f64,
        dt: f64,
        p: &CameraParams,
        rng: &mut R,
    ) {
        head.move_to(self.look, dt, p);
        self.age += dt;
        let speed = self.vel.norm();
        if speed > 0.0 {
            let v1 = (speed - decel * dt).max(0.0);
            self.pos += self.vel * (dt * (speed + v1) / (2.0 * speed));
            self.vel *= v1 / speed;
        }
        self.next_frame -= dt;
        if self.next_frame > 1e-12 {
            return;
        }
        self.next_frame += 1.0 / p.frame_rate;
        self.seen = p.sees(torso, head, ball, radius);
        if self.seen {
            self.correct(torso, ball, p, rng);
        }
        self.look = self.gaze(torso, radius, p);
    }

    /// A frame that saw the ball: the estimate moves towards the sighting.
    fn correct<R: Rng>(
        &mut self,
        torso: &Isometry3<f64>,
        ball: &Point3<f64>,
        p: &CameraParams,
        rng: &mut R,
    ) {
        let m = Self::measure(torso, ball, p, rng);
        let [a, b] = p.filter_gains;
        if self.age > p.search_after {
            self.pos = m;
            self.vel = Vector2::zeros();
        } else {
            let residual = m - self.pos;
            self.pos += residual * a;
            self.vel += residual * (b * p.frame_rate);
        }
        self.age = 0.0;
    }

    /// One sighting: the ball's distance and bearing from the robot with their noise.
    fn measure<R: Rng>(
        torso: &Isometry3<f64>,
        ball: &Point3<f64>,
        p: &CameraParams,
        rng: &mut R,
    ) -> Point2<f64> {
        let local = torso.inverse_transform_point(ball);
        let d = local.xy().coords.norm();
        let bearing = local.y.atan2(local.x);
        let nd: f64 = rng.sample(StandardNormal);
        let nb: f64 = rng.sample(StandardNormal);
        let d = (d + p.distance_sigma(d) * nd).max(0.0);
        let b = bearing + p.bearing_sigma.to_radians() * nb;
        let seen = torso.transform_point(&Point3::new(d * b.cos(), d * b.sin(), local.z));
        Point2::new(seen.x, seen.y)
    }

    /// Where the head looks: at the ball model through the camera that can centre it, or,
    /// once the ball has been lost for `search_after`, a scan left and right.
    fn gaze(&self, torso: &Isometry3<f64>, radius: f64, p: &CameraParams) -> Head {
        if self.age > p.search_after {
            let phase = (self.age - p.search_after) * 0.5;
            let tri = 2.0 * (phase - (phase + 0.5).floor()).abs();
            return Head {
                yaw: (tri * 2.0 - 1.0) * 90.0,
                pitch: 15.0,
            };
        }
        let local = torso.inverse_transform_point(&Point3::new(self.pos.x, self.pos.y, radius));
        let yaw = local.y.atan2(local.x).to_degrees();
        let d = local.xy().coords.norm();
        let down = (p.neck_height + p.top_camera[1] - local.z)
            .atan2(d)
            .to_degrees();
        let [_, hi] = pitch_range(yaw);
        let top = down - p.top_camera[2];
        let pitch = if top <= hi {
            top
        } else {
            down - p.bottom_camera[2]
        };
        Head { yaw, pitch }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn torso() -> Isometry3<f64> {
        Isometry3::translation(0.0, 0.0, 330.0)
    }

    #[test]
    fn the_camera_does_not_see_a_ball_behind_the_robot() {
        let p = CameraParams::default();
        let torso = torso();
        let behind = Point3::new(-1000.0, 0.0, 50.0);
        // Whatever the head does within its limits.
        for yaw in (-1195..=1195).step_by(5) {
            for pitch in (-385..=295).step_by(10) {
                let head = Head {
                    yaw: f64::from(yaw) / 10.0,
                    pitch: f64::from(pitch) / 10.0,
                };
                let mut h = Head::default();
                h.move_to(head, 10.0, &p);
                assert!(!p.sees(&torso, &h, &behind, 50.0), "{h:?}");
            }
        }
        // Ahead, with the head straight, the ball is seen near and far.
        let head = Head::default();
        assert!(p.sees(&torso, &head, &Point3::new(3000.0, 0.0, 50.0), 50.0));
        assert!(p.sees(&torso, &head, &Point3::new(300.0, 0.0, 50.0), 50.0));
        // Too far for 8 pixels.
        assert!(!p.sees(&torso, &head, &Point3::new(9000.0, 0.0, 50.0), 50.0));
    }

    #[test]
    fn the_head_stays_in_its_limits_and_tracks_a_ball_to_the_side() {
        let p = CameraParams::default();
        let torso = torso();
        let ball = Point3::new(300.0, 400.0, 50.0);
        let mut model = BallModel::knowing(Point2::new(ball.x, ball.y));
        let mut head = Head::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..100 {
            model.advance(&mut head, &torso, &ball, 50.0, 300.0, 0.01, &p, &mut rng);
            let [lo, hi] = pitch_range(head.yaw);
            assert!(
                head.yaw.abs() <= p.yaw_limit && head.pitch >= lo - 1e-9 && head.pitch <= hi + 1e-9
            );
        }
        assert!(model.seen && model.age < 0.05, "{model:?} {head:?}");
        // Towards the ball (atan2(400, 300) = 53.13 deg), up to the estimate's noise.
        assert!((head.yaw - 53.13).abs() < 4.0, "{head:?}");
    }

    #[test]
    fn the_noise_grows_with_distance_and_an_unseen_ball_ages() {
        let p = CameraParams::default();
        let torso = torso();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let spread = |d: f64, rng: &mut rand_chacha::ChaCha8Rng| {
            let ball = Point3::new(d, 0.0, 50.0);
            let n = 4000;
            let e2: f64 = (0..n)
                .map(|_| (BallModel::measure(&torso, &ball, &p, rng).x - d).powi(2))
                .sum();
            (e2 / f64::from(n)).sqrt()
        };
        let (near, far) = (spread(500.0, &mut rng), spread(3000.0, &mut rng));
        assert!(near < 25.0 && far > 150.0, "{near} {far}");
        let mut model = BallModel::knowing(Point2::new(1000.0, 0.0));
        let mut head = Head::default();
        let behind = Point3::new(-1000.0, 0.0, 50.0);
        for _ in 0..60 {
            model.advance(&mut head, &torso, &behind, 50.0, 300.0, 0.05, &p, &mut rng);
        }
        assert!(!model.seen && (model.age - 3.0).abs() < 1e-9);
        assert_eq!(model.pos, Point2::new(1000.0, 0.0));
    }
}
