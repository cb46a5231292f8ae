// lights.wgsl: sampling a light from a shading point (next-event estimation), the pdfs of
// reaching an emitter by BSDF sampling, in the same measure, for the MIS weights, and
// sampling an emitted ray to start a light subpath. Needs bindings.wgsl, scene.wgsl,
// mis.wgsl and environment.wgsl (the background is an environment map when
// HAS_ENVIRONMENT_MAP and a map is bound, else a constant colour sampled uniformly).
//
// An environment map has two distributions (environment.wgsl): next-event estimation, which
// MIS combines with BSDF sampling, samples the compensated one; light subpaths, where the
// map is the only technique, emit with the plain one. So every background pdf that means
// "next-event estimation picks this direction" is pick × p_comp(ω) (sample_light's pdf,
// background_light_pdf, the direct pdf sample_emission starts the recursive MIS with), and
// every one that means "a light subpath emits from this direction" is pick × p_plain(ω) ×
// the disk's area pdf (sample_emission's emission pdf, background_emission_pdf_w, and in
// sample_light's emission_pdf_ratio, divided by the former). p_comp is 0 on the texels at or
// below the mean: there the MIS weights give BSDF sampling (PT) or BSDF sampling and the
// light subpaths (BPT) the whole estimate, as they must, since next-event estimation cannot
// reach them.

struct LightSample {
    wi: vec3<f32>,          // unit direction from the shading point to the light
    dist: f32,              // distance to the sampled point; F32_MAX for directions at infinity
    target_p: vec3<f32>,    // the sampled point, offset off the emitter (finite lights only)
    li: vec3<f32>,          // incident radiance (area, background), I/d² or irradiance (delta)
    pdf: f32,               // solid-angle pdf including the pick probability; pick alone if delta
    is_delta: bool,
    // The area pdf with which this light would emit towards the shading point, divided by
    // the pick and point pdfs that next-event estimation shares with it and without the
    // receiver's cosine (BPT's MIS multiplies that in): |cos_l|·p_dir/d² for finite lights,
    // 1/(πR²) for directions at infinity (the disk the emitted rays start on), times
    // p_plain(ω) / p_comp(ω) for an environment map, whose emission and next-event
    // estimation sample different distributions.
    emission_pdf_ratio: f32,
}

fn light_sample_none() -> LightSample {
    return LightSample(vec3<f32>(0.0, 0.0, 1.0), 0.0, vec3<f32>(0.0), vec3<f32>(0.0), 0.0, true, 0.0);
}

// Solid-angle pdf of an area light's emitted direction at emitter cosine cos_l: cosine
// weighted, split evenly over both faces when the emitter is double-sided.
fn area_emission_pdf_dir(double_sided: u32, cos_l: f32) -> f32 {
    return abs(cos_l) * INV_PI * select(1.0, 0.5, double_sided != 0u);
}

// Next-event estimation's area pdf of a point on area light `index`, with the pick.
fn area_light_pdf_a(index: u32) -> f32 {
    let light = load_light(index);
    return light.radiance.w / light.position.w;
}

fn disk_pdf(light: Light) -> f32 {
    return 1.0 / (PI * light.params.w * light.params.w);
}

fn light_pick_probability(index: u32) -> f32 {
    return load_light(index).radiance.w;
}

// A uniform point on area light `light`'s triangle, with the triangle's unit front normal.
struct AreaPoint {
    p: vec3<f32>,
    n: vec3<f32>,
    b: vec2<f32>,       // barycentrics (b1, b2) of p
    radiance: vec3<f32>,
    offset_scale: vec3<f32>, // the triangle's ray-offset scales (offset_ray_origin)
}

fn area_light_point(light: Light, u: vec2<f32>) -> AreaPoint {
    let t = light.triangle;
    let v0 = tri_geometry_at(3u * t).xyz;
    let v1 = tri_geometry_at(3u * t + 1u).xyz;
    let g2 = tri_geometry_at(3u * t + 2u);
    let v2 = g2.xyz;
    let b = square_to_triangle(u);
    // An emissive texture varies the radiance over the triangle; the pick probability is
    // proportional to the textured power (src/scene/lights.rs), the point stays uniform.
    var radiance = light.radiance.rgb;
    if HAS_TEXTURES || HAS_ALPHA {
        radiance = emission_sampled_at(triangle_material(t), t, b);
    }
    return AreaPoint((1.0 - b.x - b.y) * v0 + b.x * v1 + b.y * v2, normalize(cross(v1 - v0, v2 - v0)), b, radiance,
        offset_scale_decode(bitcast<u32>(g2.w)));
}

// Samples a light (chosen by power) as seen from p. u.x picks the light, u.yz the point.
fn sample_light(p: vec3<f32>, u: vec3<f32>) -> LightSample {
    if params.light_count == 0u {
        return light_sample_none();
    }
    let index = pick_light(u.x);
    let light = load_light(index);
    let pick = light.radiance.w;
    switch light.kind {
        case LIGHT_AREA: {
            if HAS_AREA_LIGHTS {
                let point = area_light_point(light, u.yz);
                let q = point.p;
                let n = point.n;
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
                let q_off = offset_ray_origin(q, select(-n, n, cos_l > 0.0), point.offset_scale);
                let ratio = area_emission_pdf_dir(light.double_sided, cos_l) / dist2;
                return LightSample(wi, dist, q_off, point.radiance, pdf, false, ratio);
            }
        }
        case LIGHT_POINT, LIGHT_SPOT: {
            if HAS_POINT_LIGHTS || HAS_SPOT_LIGHTS {
                let d = light.position.xyz - p;
                let dist2 = dot(d, d);
                if dist2 <= 0.0 {
                    return light_sample_none();
                }
                let dist = sqrt(dist2);
                let wi = d / dist;
                var intensity = light.radiance.rgb;
                var p_dir = INV_4PI;
                if light.kind == LIGHT_SPOT {
                    let cos_axis = dot(-wi, light.direction.xyz);
                    intensity *= spot_falloff(cos_axis, light.params.x, light.direction.w);
                    p_dir = spot_falloff(cos_axis, light.params.x, light.direction.w)
                        / spot_falloff_integral(light.params.x, light.direction.w);
                }
                return LightSample(wi, dist, light.position.xyz, intensity / dist2, pick, true, p_dir / dist2);
            }
        }
        case LIGHT_DIRECTIONAL: {
            if HAS_DIRECTIONAL_LIGHTS {
                return LightSample(-light.direction.xyz, F32_MAX, vec3<f32>(0.0), light.radiance.rgb, pick, true, disk_pdf(light));
            }
        }
        case LIGHT_BACKGROUND: {
            if HAS_BACKGROUND {
                if HAS_ENVIRONMENT_MAP && env_present() {
                    // The compensated distribution; the emission's pdf of the same
                    // direction is the plain one.
                    let es = env_sample_compensated(u.yz);
                    if es.pdf <= 0.0 {
                        return light_sample_none();
                    }
                    let ratio = disk_pdf(light) * (env_sample_pdf_in(ENV_PLAIN, es) / es.pdf);
                    return LightSample(es.dir, F32_MAX, vec3<f32>(0.0), es.radiance, pick * es.pdf, false, ratio);
                }
                let wi = square_to_uniform_sphere(u.yz);
                return LightSample(wi, F32_MAX, vec3<f32>(0.0), light.radiance.rgb, pick * INV_4PI, false, disk_pdf(light));
            }
        }
        default: {}
    }
    return light_sample_none();
}

// Solid-angle pdf with which sample_light would have chosen a point on area light `index`
// seen at distance `dist` with cosine `cos_l` at the emitter.
fn area_light_pdf(index: u32, dist: f32, cos_l: f32) -> f32 {
    let light = load_light(index);
    return light.radiance.w * dist * dist / (light.position.w * max(abs(cos_l), 1e-30));
}

// The solid-angle pdf with which sample_light (next-event estimation) picks background
// direction `dir` (towards the environment): the compensated distribution's for a map.
fn background_light_pdf(dir: vec3<f32>) -> f32 {
    if params.background_light == INVALID {
        return 0.0;
    }
    var p_dir = INV_4PI;
    if HAS_ENVIRONMENT_MAP && env_present() {
        p_dir = env_compensated_pdf_w(dir);
    }
    return light_pick_probability(params.background_light) * p_dir;
}

// Radiance arriving from background direction `dir`.
fn background_radiance(dir: vec3<f32>) -> vec3<f32> {
    if params.background_light == INVALID {
        return vec3<f32>(0.0);
    }
    if HAS_ENVIRONMENT_MAP && env_present() {
        return env_radiance(dir);
    }
    return load_light(params.background_light).radiance.rgb;
}

// A ray leaving an emitter: the start of a light subpath.
struct EmittedRay {
    origin: vec3<f32>,
    dir: vec3<f32>,
    // Le·cos / pdf of the whole ray (pick, point and direction): the flux it carries.
    beta: vec3<f32>,
    mis: MisState,
    // The ray starts at infinity (directional and background lights): the first segment has
    // no distance for the MIS conversion.
    from_infinity: bool,
    valid: bool,
    // Area lights only: the emitter point as a light vertex, for the s = 1, t = 1 technique.
    point: vec3<f32>,
    normal: vec3<f32>,
    direct_pdf_a: f32,      // 0 when the light has no such vertex (delta or at infinity)
    triangle: u32,
    barycentrics: vec2<f32>,
}

fn emitted_ray_none() -> EmittedRay {
    return EmittedRay(vec3<f32>(0.0), vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0), MisState(0.0, 0.0), false, false,
        vec3<f32>(0.0), vec3<f32>(0.0, 0.0, 1.0), 0.0, INVALID, vec2<f32>(0.0));
}

// Origin on the disk of the scene's bounding sphere facing travel direction d.
fn disk_origin(light: Light, d: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
    let f = frame_from_normal(d);
    let disk = square_to_disk_concentric(u) * light.params.w;
    return light.params.xyz - d * light.params.w + disk.x * f.t + disk.y * f.b;
}

// Picks a light by power and samples an emitted ray from it (u0.x picks the light).
fn sample_emission(u0: vec3<f32>, u1: vec3<f32>, h: u32) -> EmittedRay {
    if params.light_count == 0u {
        return emitted_ray_none();
    }
    let index = pick_light(u0.x);
    let light = load_light(index);
    let pick = light.radiance.w;
    var e = emitted_ray_none();
    e.valid = true;
    switch light.kind {
        case LIGHT_AREA: {
            if HAS_AREA_LIGHTS {
                let point = area_light_point(light, u0.yz);
                let q = point.p;
                let n = point.n;
                // A double-sided emitter picks its face with u1.z.
                let side = select(1.0, -1.0, light.double_sided != 0u && u1.z < 0.5);
                let local = square_to_cosine_hemisphere(u1.xy);
                if local.z <= 0.0 {
                    return emitted_ray_none();
                }
                let direct_pdf_a = pick / light.position.w;
                let emission_pdf_w = direct_pdf_a * area_emission_pdf_dir(light.double_sided, local.z);
                e.dir = to_world(frame_from_normal(side * n), local);
                e.origin = offset_ray_origin(q, side * n, point.offset_scale);
                e.beta = point.radiance * (local.z / emission_pdf_w);
                e.mis = mis_light_start(direct_pdf_a, emission_pdf_w, local.z, false, h);
                e.point = q;
                e.normal = n;
                e.direct_pdf_a = direct_pdf_a;
                e.triangle = light.triangle;
                e.barycentrics = point.b;
            }
        }
        case LIGHT_POINT: {
            if HAS_POINT_LIGHTS {
                e.origin = light.position.xyz;
                e.dir = square_to_uniform_sphere(u1.xy);
                e.beta = light.radiance.rgb * (4.0 * PI / pick);
                e.mis = mis_light_start(pick, pick * INV_4PI, 1.0, true, h);
            }
        }
        case LIGHT_SPOT: {
            if HAS_SPOT_LIGHTS {
                let local = square_to_spot_cone(u1, light.params.x, light.direction.w);
                let p_dir = spot_cone_pdf(local, light.params.x, light.direction.w);
                if p_dir <= 0.0 {
                    return emitted_ray_none();
                }
                e.origin = light.position.xyz;
                e.dir = to_world(frame_from_normal(light.direction.xyz), local);
                let falloff = spot_falloff(local.z, light.params.x, light.direction.w);
                e.beta = light.radiance.rgb * (falloff / (pick * p_dir));
                e.mis = mis_light_start(pick, pick * p_dir, 1.0, true, h);
            }
        }
        case LIGHT_DIRECTIONAL: {
            if HAS_DIRECTIONAL_LIGHTS {
                let d = light.direction.xyz;
                e.origin = disk_origin(light, d, u1.xy);
                e.dir = d;
                e.beta = light.radiance.rgb / (pick * disk_pdf(light));
                e.mis = mis_light_start(pick, pick * disk_pdf(light), 1.0, true, h);
                e.from_infinity = true;
            }
        }
        case LIGHT_BACKGROUND: {
            if HAS_BACKGROUND {
                // The ray travels along d, away from the sampled environment direction −d.
                // p_dir: the (plain) pdf it is emitted with; p_nee: the pdf with which
                // next-event estimation would pick −d (the compensated one, perhaps 0), the
                // direct pdf of the recursive MIS.
                var d = square_to_uniform_sphere(u1.xy);
                var p_dir = INV_4PI;
                var p_nee = INV_4PI;
                var radiance = light.radiance.rgb;
                if HAS_ENVIRONMENT_MAP && env_present() {
                    let es = env_sample(u1.xy);
                    if es.pdf <= 0.0 {
                        return emitted_ray_none();
                    }
                    d = -es.dir;
                    p_dir = es.pdf;
                    p_nee = env_sample_pdf_in(ENV_COMPENSATED, es);
                    radiance = es.radiance;
                }
                let emission_pdf_w = pick * p_dir * disk_pdf(light);
                e.origin = disk_origin(light, d, u0.yz);
                e.dir = d;
                e.beta = radiance / emission_pdf_w;
                e.mis = mis_light_start(pick * p_nee, emission_pdf_w, 1.0, false, h);
                e.from_infinity = true;
            }
        }
        default: {
            return emitted_ray_none();
        }
    }
    return e;
}

// The pdf with which a light subpath would be emitted from background direction `dir`
// (pick × the plain distribution's pdf × the disk's area pdf), for the MIS weight of an eye
// subpath that escapes along `dir` (see mis_weight_emitter_hit; its direct pdf is
// background_light_pdf, the compensated one).
fn background_emission_pdf_w(dir: vec3<f32>) -> f32 {
    if params.background_light == INVALID {
        return 0.0;
    }
    var p_dir = INV_4PI;
    if HAS_ENVIRONMENT_MAP && env_present() {
        p_dir = env_pdf_w(dir);
    }
    let light = load_light(params.background_light);
    return light.radiance.w * p_dir * disk_pdf(light);
}
