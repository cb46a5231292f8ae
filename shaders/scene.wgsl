// scene.wgsl: ray queries against the scene buffers (stack-based BVH traversal, closest and
// any hit) and the surface at a hit. Needs bindings.wgsl.

const TRAVERSAL_STACK: u32 = 64u;   // = bvh::MAX_DEPTH on the CPU

struct Hit {
    t: f32,
    b1: f32,
    b2: f32,
    tri: u32,   // INVALID: miss
}

fn safe_inverse(d: vec3<f32>) -> vec3<f32> {
    let tiny = vec3<f32>(1e-30);
    return 1.0 / select(d, select(-tiny, tiny, d >= vec3<f32>(0.0)), abs(d) < tiny);
}

// Closest hit in (0, t_max), or tri = INVALID. With `any_hit` it returns the first hit found.
fn trace_ray(org: vec3<f32>, dir: vec3<f32>, t_max_in: f32, any_hit: bool) -> Hit {
    let sh = ray_shear(dir);
    let inv_dir = safe_inverse(dir);
    var hit = Hit(t_max_in, 0.0, 0.0, INVALID);
    var stack: array<u32, TRAVERSAL_STACK>;
    var sp = 0u;
    var node_index = 0u;
    if intersect_aabb(org, inv_dir, bvh_nodes[0].bmin, bvh_nodes[0].bmax, hit.t) == F32_MAX {
        return hit;
    }
    loop {
        let node = bvh_nodes[node_index];
        if node.count > 0u {
            for (var i = 0u; i < node.count; i += 1u) {
                let tri = node.left_or_first + i;
                let v0 = tri_geometry[3u * tri].xyz;
                let v1 = tri_geometry[3u * tri + 1u].xyz;
                let v2 = tri_geometry[3u * tri + 2u].xyz;
                let r = intersect_triangle(org, sh, v0, v1, v2, hit.t);
                if r.x > 0.0 && !(HAS_ALPHA && alpha_passes(tri, r.yz, org, dir)) {
                    hit = Hit(r.x, r.y, r.z, tri);
                    if any_hit {
                        return hit;
                    }
                }
            }
        } else {
            let l = node.left_or_first;
            let left = bvh_nodes[l];
            let right = bvh_nodes[l + 1u];
            let tl = intersect_aabb(org, inv_dir, left.bmin, left.bmax, hit.t);
            let tr = intersect_aabb(org, inv_dir, right.bmin, right.bmax, hit.t);
            if tl != F32_MAX && tr != F32_MAX {
                // Visit the nearer child first; push the farther one.
                let near_is_left = tl <= tr;
                stack[sp] = select(l, l + 1u, near_is_left);
                sp += 1u;
                node_index = select(l + 1u, l, near_is_left);
                continue;
            }
            if tl != F32_MAX {
                node_index = l;
                continue;
            }
            if tr != F32_MAX {
                node_index = l + 1u;
                continue;
            }
        }
        if sp == 0u {
            break;
        }
        sp -= 1u;
        node_index = stack[sp];
    }
    return hit;
}

fn trace_closest(org: vec3<f32>, dir: vec3<f32>, t_max: f32) -> Hit {
    return trace_ray(org, dir, t_max, false);
}

fn trace_occluded(org: vec3<f32>, dir: vec3<f32>, t_max: f32) -> bool {
    return trace_ray(org, dir, t_max, true).tri != INVALID;
}

struct SurfacePoint {
    p: vec3<f32>,
    ng: vec3<f32>,      // unit geometric normal; its side is the front (counter-clockwise) face
    ns: vec3<f32>,      // unit shading normal, on the same side as ng
    material: u32,
    light: u32,         // area-light index of the triangle, or INVALID
    area: f32,
    b: vec2<f32>,       // barycentrics (b1, b2) of p, for textures
}

fn surface_at(hit: Hit) -> SurfacePoint {
    let g0 = tri_geometry[3u * hit.tri];
    let g1 = tri_geometry[3u * hit.tri + 1u];
    let g2 = tri_geometry[3u * hit.tri + 2u];
    let b0 = 1.0 - hit.b1 - hit.b2;
    // Barycentric interpolation is more accurate than org + t·dir far from the origin.
    let p = b0 * g0.xyz + hit.b1 * g1.xyz + hit.b2 * g2.xyz;
    let c = cross(g1.xyz - g0.xyz, g2.xyz - g0.xyz);
    let len = length(c);
    let ng = c / max(len, 1e-30);
    let nn = tri_normals[hit.tri];
    var ns = b0 * oct_decode(nn.x) + hit.b1 * oct_decode(nn.y) + hit.b2 * oct_decode(nn.z);
    let ns_len = length(ns);
    ns = select(ng, ns / ns_len, ns_len > 1e-6);
    let material = bitcast<u32>(g0.w);
    let b = vec2<f32>(hit.b1, hit.b2);
    if HAS_NORMAL_MAPS {
        ns = normal_mapped(material, hit.tri, b, ns);
    }
    ns = select(-ns, ns, dot(ns, ng) >= 0.0);
    return SurfacePoint(p, ng, ns, material, bitcast<u32>(g1.w), 0.5 * len, b);
}

// The material index of triangle `tri`.
fn triangle_material(tri: u32) -> u32 {
    return bitcast<u32>(tri_geometry[3u * tri].w);
}

// Index i with light_cdf[i] <= u < light_cdf[i + 1].
fn pick_light(u: f32) -> u32 {
    var lo = 0u;
    var hi = params.light_count;
    while lo + 1u < hi {
        let mid = (lo + hi) / 2u;
        if light_cdf[mid] <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}
