// lights.wgsl: sampling a light from a shading point (next-event estimation) and the pdf of
// reaching an emitter by BSDF sampling, in the same measure, for the MIS weights. Needs
// bindings.wgsl and scene.wgsl.

struct LightSample {
    wi: vec3<f32>,          // unit direction from the shading point to the light
    dist: f32,              // distance to the sampled point; F32_MAX for directions at infinity
    target_p: vec3<f32>,    // the sampled point, offset off the emitter (finite lights only)
    li: vec3<f32>,          // incident radiance (area, background), I/d² or irradiance (delta)
    pdf: f32,               // solid-angle pdf including the pick probability; pick alone if delta
    is_delta: bool,
}

fn light_sample_none() -> LightSample {
    return LightSample(vec3<f32>(0.0, 0.0, 1.0), 0.0, vec3<f32>(0.0), vec3<f32>(0.0), 0.0, true);
}

fn light_pick_probability(index: u32) -> f32 {
    return lights[index].radiance.w;
}

// Samples a light (chosen by power) as seen from p. u.x picks the light, u.yz the point.
fn sample_light(p: vec3<f32>, u: vec3<f32>) -> LightSample {
    if params.light_count == 0u {
        return light_sample_none();
    }
    let index = pick_light(u.x);
    let light = lights[index];
    let pick = light.radiance.w;
    switch light.kind {
        case LIGHT_AREA: {
            let t = light.triangle;
            let v0 = tri_geometry[3u * t].xyz;
            let v1 = tri_geometry[3u * t + 1u].xyz;
            let v2 = tri_geometry[3u * t + 2u].xyz;
            let b = square_to_triangle(u.yz);
            let q = (1.0 - b.x - b.y) * v0 + b.x * v1 + b.y * v2;
            let n = normalize(cross(v1 - v0, v2 - v0));
            let d = q - p;
            let dist2 = dot(d, d);
            if dist2 <= 0.0 {
                return light_sample_none();
            }
            let dist = sqrt(dist2);
            let wi = d / dist;
            let cos_l = -dot(wi, n);
            if cos_l == 0.0 || (cos_l < 0.0 && light.double_sided == 0u) {
                return light_sample_none();
            }
            let pdf = pick * dist2 / (light.position.w * abs(cos_l));
            let q_off = offset_ray_origin(q, select(-n, n, cos_l > 0.0));
            return LightSample(wi, dist, q_off, light.radiance.rgb, pdf, false);
        }
        case LIGHT_POINT, LIGHT_SPOT: {
            let d = light.position.xyz - p;
            let dist2 = dot(d, d);
            if dist2 <= 0.0 {
                return light_sample_none();
            }
            let dist = sqrt(dist2);
            let wi = d / dist;
            var intensity = light.radiance.rgb;
            if light.kind == LIGHT_SPOT {
                intensity *= spot_falloff(dot(-wi, light.direction.xyz), light.params.x, light.direction.w);
            }
            return LightSample(wi, dist, light.position.xyz, intensity / dist2, pick, true);
        }
        case LIGHT_DIRECTIONAL: {
            return LightSample(-light.direction.xyz, F32_MAX, vec3<f32>(0.0), light.radiance.rgb, pick, true);
        }
        case LIGHT_BACKGROUND: {
            let wi = square_to_uniform_sphere(u.yz);
            return LightSample(wi, F32_MAX, vec3<f32>(0.0), light.radiance.rgb, pick * INV_4PI, false);
        }
        default: {
            return light_sample_none();
        }
    }
}

// Solid-angle pdf with which sample_light would have chosen a point on area light `index`
// seen at distance `dist` with cosine `cos_l` at the emitter.
fn area_light_pdf(index: u32, dist: f32, cos_l: f32) -> f32 {
    let light = lights[index];
    return light.radiance.w * dist * dist / (light.position.w * max(abs(cos_l), 1e-30));
}

fn background_light_pdf() -> f32 {
    if params.background_light == INVALID {
        return 0.0;
    }
    return light_pick_probability(params.background_light) * INV_4PI;
}

fn background_radiance() -> vec3<f32> {
    if params.background_light == INVALID {
        return vec3<f32>(0.0);
    }
    return lights[params.background_light].radiance.rgb;
}
