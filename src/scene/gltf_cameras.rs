//! glTF cameras for the importer: the perspective ones are collected during the node walk,
//! and one is picked by name (or the first, or one made up to frame the scene's bounds).

use super::*;

pub(super) struct CameraCandidate {
    camera_name: Option<String>,
    node_name: Option<String>,
    label: String,
    world: Mat4,
    yfov: f32,
}

impl Importer<'_> {
    pub(super) fn add_camera(
        &mut self,
        cam: &gltf::Camera,
        node: &gltf::Node,
        world: Mat4,
        what: &str,
    ) -> Res<()> {
        let label = quoted(cam.name(), "camera", cam.index());
        match cam.projection() {
            gltf::camera::Projection::Orthographic(_) => {
                log::warn!("{}: {label} on {what} is orthographic; skipped", self.label);
            }
            gltf::camera::Projection::Perspective(p) => {
                let yfov = p.yfov();
                if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                    return Err(format!("{label} on {what}: yfov {yfov} must be in (0, pi)"));
                }
                self.cameras.push(CameraCandidate {
                    camera_name: cam.name().map(str::to_string),
                    node_name: node.name().map(str::to_string),
                    label: format!("{label} on {what}"),
                    world,
                    yfov,
                });
            }
        }
        Ok(())
    }

    pub(super) fn pick_camera(&self, wanted: Option<&str>) -> Res<Camera> {
        let bounds = &self.s.bounds;
        let chosen = match wanted {
            Some(name) => {
                let is = |s: &Option<String>| s.as_deref() == Some(name);
                let found = self
                    .cameras
                    .iter()
                    .find(|c| is(&c.camera_name) || is(&c.node_name));
                if found.is_none() {
                    let available: Vec<&str> =
                        self.cameras.iter().map(|c| c.label.as_str()).collect();
                    let list = if available.is_empty() {
                        "the file has no perspective camera".to_string()
                    } else {
                        format!("available: {}", available.join(", "))
                    };
                    return Err(format!("camera '{name}' not found ({list})"));
                }
                found
            }
            None => self.cameras.first(),
        };
        let Some(c) = chosen else {
            log::warn!(
                "{}: no perspective camera; framing the scene bounds",
                self.label
            );
            let radius = (0.5 * bounds.extent().length()).max(1e-3);
            let distance = radius / (0.5 * AUTO_YFOV).sin();
            let eye = bounds.center() + Vec3::Z * distance;
            if !eye.is_finite() {
                return Err(format!(
                    "the scene (bounds {} to {}) is too large to frame with an automatic \
                     camera; add a perspective camera",
                    bounds.min, bounds.max
                ));
            }
            return Ok(Camera {
                name: "auto".into(),
                camera_to_world: Mat4::from_translation(eye),
                yfov: AUTO_YFOV,
            });
        };
        // Remove scale (and shear): Gram-Schmidt from the viewing axis, then the up axis.
        let (x, y, z) = (
            c.world.x_axis.truncate(),
            c.world.y_axis.truncate(),
            c.world.z_axis.truncate(),
        );
        let degenerate = || format!("{}: degenerate camera transform", c.label);
        let z = z.try_normalize().ok_or_else(degenerate)?;
        let y = (y - y.dot(z) * z)
            .try_normalize()
            .or_else(|| z.cross(x).try_normalize())
            .ok_or_else(degenerate)?;
        let x = y.cross(z);
        let t = c.world.w_axis;
        Ok(Camera {
            name: c
                .camera_name
                .clone()
                .or_else(|| c.node_name.clone())
                .unwrap_or_else(|| "camera".into()),
            camera_to_world: Mat4::from_cols(
                x.extend(0.0),
                y.extend(0.0),
                z.extend(0.0),
                Vec4::new(t.x, t.y, t.z, 1.0),
            ),
            yfov: c.yfov,
        })
    }
}
