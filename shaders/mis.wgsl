// mis.wgsl: the recursive multiple-importance-sampling weights of bidirectional path tracing,
// in the formulation of Georgiev, "Implementing Vertex Connection and Merging" (2012), as in
// SmallVCM without the merging terms. Pure: no bindings, so the tests call these functions
// directly and compare them with a Rust f64 re-walk over every (s,t) (tests/gpu/mis.rs).
//
// Each subpath carries two running quantities (tech. rep. eqs. 31–36):
//   dvcm: the (heuristic-mapped) ratio that lets the next connection account for the technique
//         that would have sampled the current vertex from the other side;
//   dvc:  the sum over all techniques further back along the subpath.
// All pdfs here are solid-angle pdfs (suffix _w) or area pdfs (suffix _a). Cosines are taken
// against geometric normals, since they convert between the two measures. Russian roulette
// is left out of both the forward and the reverse pdfs (DESIGN.md allows either choice).
//
// `h` is the heuristic: MIS_BALANCE or MIS_POWER (β = 2). Every weight is 1 / (1 + Σ ratios)
// and a ratio of ∞ (or a NaN from ∞·0) gives the weight 0, never a NaN.

const MIS_BALANCE: u32 = 0u;
const MIS_POWER: u32 = 1u;

struct MisState {
    dvcm: f32,
    dvc: f32,
}

// The heuristic's map from a pdf ratio to its weight term.
fn mis(x: f32, h: u32) -> f32 {
    return select(x, x * x, h == MIS_POWER);
}

// 1 / (1 + others), 0 when the sum overflowed or is not a number.
fn mis_weight_from_ratios(others: f32) -> f32 {
    if !(others < F32_MAX) {
        return 0.0;
    }
    return 1.0 / (1.0 + others);
}

// The camera ray: camera_pdf_w is the solid-angle pdf of its direction per unit pixel area
// (image_plane_dist² / cos³θ). light_paths is the number of light subpaths that splat into
// the image per iteration (the sample count of the t = 1 technique), or 0 when light tracing
// is not one of the techniques (path tracing).
fn mis_camera_start(camera_pdf_w: f32, light_paths: f32, h: u32) -> MisState {
    return MisState(mis(light_paths / camera_pdf_w, h), 0.0);
}

// A light subpath leaving its emitter. direct_pdf_a: the pdf with which next-event estimation
// picks this point (area measure incl. the pick probability; solid angle for infinite lights;
// the pick probability alone for delta positions). emission_pdf_w: the pdf of the whole emitted
// ray (point and direction, incl. the pick). cos_light: the emitter cosine (1 for infinite
// lights). Delta lights cannot be reached by any technique that hits them, so dvc starts at 0.
fn mis_light_start(direct_pdf_a: f32, emission_pdf_w: f32, cos_light: f32, delta_light: bool, h: u32) -> MisState {
    var s = MisState(mis(direct_pdf_a / emission_pdf_w, h), 0.0);
    if !delta_light {
        s.dvc = mis(cos_light / emission_pdf_w, h);
    }
    return s;
}

// After a segment of length dist that reaches a surface at |cos_in| (geometric). The first
// segment from an infinite light (from_infinity) has no distance to convert.
fn mis_after_segment(s: MisState, dist: f32, cos_in: f32, from_infinity: bool, h: u32) -> MisState {
    var r = s;
    if !from_infinity {
        r.dvcm *= mis(dist * dist, h);
    }
    let c = mis(cos_in, h);
    r.dvcm /= c;
    r.dvc /= c;
    return r;
}

// After sampling a direction at a vertex: pdf_fwd_w of the sampled direction, pdf_rev_w of the
// reverse one (both at this vertex), cos_out = |cos| of the sampled direction (geometric).
// A delta lobe (pdf_fwd_w = 0) leaves nothing to connect to here: only dvc carries on.
fn mis_after_scatter(s: MisState, pdf_fwd_w: f32, pdf_rev_w: f32, cos_out: f32, h: u32) -> MisState {
    if pdf_fwd_w <= 0.0 {
        return MisState(0.0, s.dvc * mis(cos_out, h));
    }
    let dvc = mis(cos_out / pdf_fwd_w, h) * (s.dvc * mis(pdf_rev_w, h) + s.dvcm);
    return MisState(mis(1.0 / pdf_fwd_w, h), dvc);
}

// s = 0: the eye subpath hit an emitter (or escaped to the background). direct_pdf_a and
// emission_pdf_w are as in mis_light_start for the point that was hit. `connections` is false
// for path tracing, where only next-event estimation competes.
fn mis_weight_emitter_hit(eye: MisState, direct_pdf_a: f32, emission_pdf_w: f32, connections: bool, h: u32) -> f32 {
    var others = mis(direct_pdf_a, h) * eye.dvcm;
    if connections {
        others += mis(emission_pdf_w, h) * eye.dvc;
    }
    return mis_weight_from_ratios(others);
}

// s = 1: next-event estimation. bsdf_pdf_w: the BSDF's pdf of the light direction (0 for a
// delta light, which BSDF sampling cannot hit); light_pdf_w: the light sample's solid-angle pdf;
// emission_pdf_a: the area pdf with which the light would have emitted towards this vertex,
// divided by the pick and point pdf they share; bsdf_rev_pdf_w: the BSDF's pdf of the direction
// back to the previous eye vertex, given the light direction.
fn mis_weight_light_sample(eye: MisState, bsdf_pdf_w: f32, light_pdf_w: f32, emission_pdf_a: f32, bsdf_rev_pdf_w: f32, connections: bool, h: u32) -> f32 {
    var others = mis(bsdf_pdf_w / light_pdf_w, h);
    if connections {
        others += mis(emission_pdf_a, h) * (eye.dvcm + eye.dvc * mis(bsdf_rev_pdf_w, h));
    }
    return mis_weight_from_ratios(others);
}

// t = 1: a light vertex connected to the camera. camera_pdf_a: the area pdf with which the
// camera would have sampled this vertex (per unit pixel area); bsdf_rev_pdf_w: the light
// vertex BSDF's pdf of the direction back along the light subpath, given the camera direction.
fn mis_weight_camera_connection(light: MisState, camera_pdf_a: f32, light_paths: f32, bsdf_rev_pdf_w: f32, h: u32) -> f32 {
    let others = mis(camera_pdf_a / light_paths, h) * (light.dvcm + light.dvc * mis(bsdf_rev_pdf_w, h));
    return mis_weight_from_ratios(others);
}

// s ≥ 2, t ≥ 2: an eye vertex connected to a light vertex. eye_pdf_a: the area pdf with which
// the eye vertex's BSDF would have sampled the light vertex; eye_rev_pdf_w: the eye BSDF's pdf
// of the direction back along the eye subpath, given the connection; likewise for the light
// side.
fn mis_weight_connection(eye: MisState, light: MisState, eye_pdf_a: f32, eye_rev_pdf_w: f32, light_pdf_a: f32, light_rev_pdf_w: f32, h: u32) -> f32 {
    let w_light = mis(eye_pdf_a, h) * (light.dvcm + light.dvc * mis(light_rev_pdf_w, h));
    let w_eye = mis(light_pdf_a, h) * (eye.dvcm + eye.dvc * mis(eye_rev_pdf_w, h));
    return mis_weight_from_ratios(w_light + w_eye);
}
