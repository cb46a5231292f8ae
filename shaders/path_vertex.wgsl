// path_vertex.wgsl: reading a stored PathVertex back for a connection: its MIS state and its
// BSDF in the shading frame on the side of wo. Needs bindings.wgsl and mis.wgsl.

fn vertex_mis_state(v: PathVertex) -> MisState {
    return MisState(v.throughput.w, v.wo.w);
}

struct VertexBsdf {
    m: Material,
    p: vec3<f32>,
    ns: vec3<f32>,
    ng: vec3<f32>,
    wo: vec3<f32>,
    front: bool,        // wo is on the geometric front side
    side: f32,          // +1 or −1: the side of ng that wo is on
    frame: Frame,       // shading frame with z = side·ns
    offset_scale: vec3<f32>, // the triangle's ray-offset scales (offset_ray_origin)
}

// A stored vertex keeps its triangle (position.w) and its barycentrics (normals.z, as
// pack2x16unorm), from which its material is evaluated again.
fn vertex_barycentrics(v: PathVertex) -> vec2<f32> {
    return unpack2x16unorm(v.normals.z);
}

fn vertex_material(v: PathVertex) -> Material {
    let tri = bitcast<u32>(v.position.w);
    return shading_material(triangle_material(tri), tri, vertex_barycentrics(v));
}

// The BSDF of material m at p, seen from wo.
fn surface_bsdf(m: Material, p: vec3<f32>, ns: vec3<f32>, ng: vec3<f32>, wo: vec3<f32>, offset_scale: vec3<f32>) -> VertexBsdf {
    let front = dot(wo, ng) > 0.0;
    let side = select(-1.0, 1.0, front);
    return VertexBsdf(m, p, ns, ng, wo, front, side, frame_from_normal(side * ns), offset_scale);
}

fn vertex_bsdf(v: PathVertex) -> VertexBsdf {
    let tri = bitcast<u32>(v.position.w);
    return surface_bsdf(vertex_material(v), v.position.xyz, oct_decode(v.normals.x), oct_decode(v.normals.y), v.wo.xyz,
        triangle_offset_scale(tri));
}

// Whether a connection may leave vertex b in a direction with geometric cosine cos_g (against
// side·ng, so > 0 on wo's side) and shading-frame cosine cos_s: on wo's side for reflection,
// across the surface for a transmitting BSDF, and never where the two normals disagree (a
// shading normal that bends a direction across the surface would leak light), as scatter.wgsl.
fn connectable_direction(b: VertexBsdf, cos_g: f32, cos_s: f32) -> bool {
    if cos_g > 0.0 {
        return cos_s > 0.0;
    }
    return cos_g < 0.0 && cos_s < 0.0 && bsdf_transmits(b.m);
}

// The ray offset direction at b for a connection leaving with geometric cosine cos_g.
fn connection_offset_normal(b: VertexBsdf, cos_g: f32) -> vec3<f32> {
    return select(-b.side, b.side, cos_g > 0.0) * b.ng;
}
