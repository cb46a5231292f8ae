// camera.wgsl: the pinhole camera's importance. Its pdfs are per unit pixel area, so the
// image-plane distance is in pixels (params.image_plane_dist) and a pixel's importance is
// normalised to 1 over its footprint (DESIGN.md). Needs bindings.wgsl.

// Solid-angle pdf of a camera ray direction, per unit pixel area: D² / cos³θ.
fn camera_pdf_w(dir: vec3<f32>) -> f32 {
    let cos_theta = dot(dir, normalize(params.cam_forward.xyz));
    let d = params.image_plane_dist;
    return d * d / (cos_theta * cos_theta * cos_theta);
}

// Where a point projects into the image.
struct CameraProjection {
    pixel: u32,
    valid: bool,
    dir_to_camera: vec3<f32>,   // unit, from the point to the pinhole
    dist: f32,
    pdf_w: f32,                 // camera_pdf_w of the ray through the point
}

fn project_to_camera(p: vec3<f32>) -> CameraProjection {
    var r = CameraProjection(0u, false, vec3<f32>(0.0, 0.0, 1.0), 0.0, 0.0);
    let u = p - params.cam_origin.xyz;
    let forward = normalize(params.cam_forward.xyz);
    let z = dot(u, forward);
    let dist = length(u);
    if z <= 0.0 || dist <= 0.0 {
        return r;
    }
    // p lies on the ray forward + x·right + y·up (right and up are orthogonal to forward).
    let right = params.cam_right.xyz;
    let up = params.cam_up.xyz;
    let ndc_x = dot(u, right) / (z * dot(right, right));
    let ndc_y = dot(u, up) / (z * dot(up, up));
    let fx = (ndc_x + 1.0) * 0.5 * f32(params.width);
    let fy = (1.0 - ndc_y) * 0.5 * f32(params.height);
    if !(fx >= 0.0 && fx < f32(params.width) && fy >= 0.0 && fy < f32(params.height)) {
        return r;
    }
    let px = min(u32(fx), params.width - 1u);
    let py = min(u32(fy), params.height - 1u);
    r.pixel = py * params.width + px;
    r.valid = true;
    r.dir_to_camera = -u / dist;
    r.dist = dist;
    r.pdf_w = camera_pdf_w(u / dist);
    return r;
}
