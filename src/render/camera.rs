//! The pinhole camera as the eye pass sees it: origin and the three scaled axes.

use crate::gpu::layout::FrameParams;
use crate::scene::Camera;

/// Fills the camera fields of `p` for an image of `width`×`height` (square pixels; the
/// vertical field of view is the glTF yfov).
pub fn set_camera(p: &mut FrameParams, camera: &Camera, width: u32, height: u32) {
    let m = camera.camera_to_world;
    let tan_half = (0.5 * camera.yfov).tan();
    let aspect = width as f32 / height as f32;
    let right = m.x_axis.truncate().normalize() * (tan_half * aspect);
    let up = m.y_axis.truncate().normalize() * tan_half;
    let forward = -m.z_axis.truncate().normalize();
    p.cam_origin = m.w_axis.truncate().extend(1.0).to_array();
    p.cam_right = right.extend(0.0).to_array();
    p.cam_up = up.extend(0.0).to_array();
    p.cam_forward = forward.extend(0.0).to_array();
    // The camera's pdfs are per unit pixel area: the image plane sits this many pixels away.
    p.image_plane_dist = height as f32 / (2.0 * tan_half);
}
