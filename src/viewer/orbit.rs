//! The viewer's camera controller: orbit about a target, pan, dolly and WASD fly, starting
//! from the scene's glTF camera. glTF is Y-up, so yaw turns about +Y and pitch stays short of
//! the poles (the view never rolls).

use crate::scene::{Aabb, Camera};
use glam::{Mat4, Vec3};

/// Pitch stays this far from ±90°, where yaw would be undefined.
const MAX_PITCH: f32 = 1.55;

#[derive(Clone, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point the camera orbits and looks at.
    pub target: Vec3,
    /// Eye to target, in scene units.
    pub distance: f32,
    /// Radians about +Y; 0 looks along −Z.
    pub yaw: f32,
    /// Radians above the horizon of the view direction.
    pub pitch: f32,
    pub yfov: f32,
    pub name: String,
    /// The scene's size, which scales the pan, dolly and fly speeds.
    scale: f32,
}

impl OrbitCamera {
    /// The controller that reproduces `camera`, orbiting the point on its view axis
    /// nearest to the centre of `bounds`.
    pub fn from_camera(camera: &Camera, bounds: &Aabb) -> OrbitCamera {
        let m = camera.camera_to_world;
        let eye = m.w_axis.truncate();
        let forward = (-m.z_axis.truncate()).normalize_or(Vec3::NEG_Z);
        let scale = if bounds.is_empty() {
            1.0
        } else {
            bounds.extent().length().max(1e-6)
        };
        let centre = if bounds.is_empty() {
            eye + forward
        } else {
            bounds.center()
        };
        let distance = (centre - eye).dot(forward).max(0.05 * scale);
        let pitch = forward
            .y
            .clamp(-1.0, 1.0)
            .asin()
            .clamp(-MAX_PITCH, MAX_PITCH);
        let yaw = (-forward.x).atan2(-forward.z);
        OrbitCamera {
            target: eye + forward * distance,
            distance,
            yaw,
            pitch,
            yfov: camera.yfov,
            name: camera.name.clone(),
            scale,
        }
    }

    /// Unit view direction.
    pub fn forward(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(-sy * cp, sp, -cy * cp)
    }

    pub fn eye(&self) -> Vec3 {
        self.target - self.forward() * self.distance
    }

    /// The pinhole camera the renderer takes.
    pub fn camera(&self) -> Camera {
        let forward = self.forward();
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let up = right.cross(forward);
        Camera {
            name: self.name.clone(),
            camera_to_world: Mat4::from_cols(
                right.extend(0.0),
                up.extend(0.0),
                (-forward).extend(0.0),
                self.eye().extend(1.0),
            ),
            yfov: self.yfov,
        }
    }

    /// Turns about the target by the given radians (dragging right turns the view left,
    /// as if the scene were grabbed).
    pub fn orbit(&mut self, d_yaw: f32, d_pitch: f32) {
        self.yaw += d_yaw;
        self.pitch = (self.pitch + d_pitch).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Moves target and eye in the view plane by fractions of the view height at the
    /// target's distance (so a drag keeps the grabbed point under the cursor).
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let c = self.camera();
        let right = c.camera_to_world.x_axis.truncate();
        let up = c.camera_to_world.y_axis.truncate();
        let height = 2.0 * self.distance * (0.5 * self.yfov).tan();
        self.target += (-dx * right + dy * up) * height;
    }

    /// Moves the eye towards (positive) or away from the target by a factor per step.
    pub fn dolly(&mut self, steps: f32) {
        let min = 1e-4 * self.scale;
        self.distance = (self.distance * 0.9f32.powf(steps)).max(min);
    }

    /// Flies eye and target together: `forward`, `right`, `up` in [−1, 1] for `seconds`.
    pub fn fly(&mut self, forward: f32, right: f32, up: f32, seconds: f32) {
        let c = self.camera();
        let speed = 0.5 * self.scale;
        let step =
            self.forward() * forward + c.camera_to_world.x_axis.truncate() * right + Vec3::Y * up;
        self.target += step * speed * seconds;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds() -> Aabb {
        let mut b = Aabb::EMPTY;
        b.grow(Vec3::new(-1.0, 0.0, -1.0));
        b.grow(Vec3::new(1.0, 2.0, 1.0));
        b
    }

    fn look_at(eye: Vec3, target: Vec3) -> Camera {
        let view = Mat4::look_at_rh(eye, target, Vec3::Y);
        Camera {
            name: "test".into(),
            camera_to_world: view.inverse(),
            yfov: 0.7,
        }
    }

    fn assert_close(a: Mat4, b: Mat4) {
        let d = (a - b)
            .to_cols_array()
            .iter()
            .fold(0.0f32, |m, x| m.max(x.abs()));
        assert!(d < 1e-4, "{a:?}\n!=\n{b:?}");
    }

    #[test]
    fn reproduces_the_gltf_camera() {
        for (eye, target) in [
            (Vec3::new(0.0, 1.0, 3.9), Vec3::new(0.0, 1.0, 0.0)),
            (Vec3::new(2.0, 3.0, -4.0), Vec3::new(0.5, 0.2, 0.0)),
            (Vec3::new(-3.0, 0.5, 0.1), Vec3::ZERO),
        ] {
            let cam = look_at(eye, target);
            let orbit = OrbitCamera::from_camera(&cam, &bounds());
            assert_close(orbit.camera().camera_to_world, cam.camera_to_world);
            assert_eq!(orbit.yfov, cam.yfov);
        }
    }

    #[test]
    fn orbit_keeps_the_distance_to_the_target() {
        let mut o =
            OrbitCamera::from_camera(&look_at(Vec3::new(0.0, 1.0, 4.0), Vec3::Y), &bounds());
        let (target, d) = (o.target, o.distance);
        o.orbit(0.8, 0.3);
        assert!((o.eye().distance(target) - d).abs() < 1e-4);
        assert_eq!(o.target, target);
        o.orbit(0.0, 10.0);
        assert!(o.pitch <= MAX_PITCH && o.forward().is_finite());
        let c = o.camera().camera_to_world;
        assert!((c.x_axis.truncate().dot(c.y_axis.truncate())).abs() < 1e-5);
    }

    #[test]
    fn pan_moves_in_the_view_plane_and_dolly_approaches_the_target() {
        let mut o =
            OrbitCamera::from_camera(&look_at(Vec3::new(0.0, 1.0, 4.0), Vec3::Y), &bounds());
        let before = o.clone();
        o.pan(0.1, 0.0);
        let moved = o.target - before.target;
        assert!(
            moved.dot(before.forward()).abs() < 1e-5,
            "pan left the view plane"
        );
        assert!(moved.x < 0.0, "dragging right moves the scene right");
        o.dolly(3.0);
        assert!(o.distance < before.distance);
        o.dolly(1e6);
        assert!(o.distance > 0.0 && o.eye().is_finite());
    }

    #[test]
    fn fly_moves_eye_and_target_together() {
        let mut o =
            OrbitCamera::from_camera(&look_at(Vec3::new(0.0, 1.0, 4.0), Vec3::Y), &bounds());
        let (eye, forward) = (o.eye(), o.forward());
        o.fly(1.0, 0.0, 0.0, 0.5);
        let step = o.eye() - eye;
        assert!(step.normalize().dot(forward) > 0.999);
        assert!((o.distance - o.eye().distance(o.target)).abs() < 1e-4);
    }
}
