// scene.wgsl: ray queries against the scene buffers (stack-based wide-BVH traversal, closest
// and any hit) and the surface at a hit. Needs bindings.wgsl.

// TRAVERSAL_STACK, the stack's entries, is declared before this module by src/gpu/shaders.rs:
// the scene's own bound (WideBvh::traversal_stack), not the 64 that any tree keeps within.
// A leaf on the stack: LEAF_FLAG | first triangle << 3 | (triangles − 1).
const LEAF_FLAG: u32 = 0x80000000u;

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

// The four children's bounds on one axis from their bytes in `word`: origin + q · step, as
// src/scene/bvh_quantized.rs decodes them (the product is exact, the sum rounds once).
fn grid_bounds(word: u32, origin: f32, step: f32) -> vec4<f32> {
    let q = (vec4<u32>(word) >> vec4<u32>(0u, 8u, 16u, 24u)) & vec4<u32>(0xffu);
    return origin + vec4<f32>(q) * step;
}

// The slab test of all four children of n at once: each child's entry distance, or F32_MAX
// where the ray misses its box within t_max (or the slot is empty). The exit distance is
// widened by 1 + 2γ(3), so the test stays conservative in floating point (pbrt-v4 §6.8); the
// decoded boxes hold the exact ones (bvh_quantized.rs).
fn intersect_children(n: QuantizedNode, kinds: vec4<u32>, org: vec3<f32>, inv_dir: vec3<f32>, t_max: f32) -> vec4<f32> {
    let origin = bitcast<vec3<f32>>(n.grid.xyz);
    let step = bitcast<vec3<f32>>(((vec3<u32>(n.grid.w) >> vec3<u32>(0u, 8u, 16u)) & vec3<u32>(0xffu)) << vec3<u32>(23u));
    let tx0 = (grid_bounds(n.q_lo.x, origin.x, step.x) - org.x) * inv_dir.x;
    let tx1 = (grid_bounds(n.q_lo.w, origin.x, step.x) - org.x) * inv_dir.x;
    let ty0 = (grid_bounds(n.q_lo.y, origin.y, step.y) - org.y) * inv_dir.y;
    let ty1 = (grid_bounds(n.q_hi_base.x, origin.y, step.y) - org.y) * inv_dir.y;
    let tz0 = (grid_bounds(n.q_lo.z, origin.z, step.z) - org.z) * inv_dir.z;
    let tz1 = (grid_bounds(n.q_hi_base.y, origin.z, step.z) - org.z) * inv_dir.z;
    let enter = max(max(min(tx0, tx1), min(ty0, ty1)), max(min(tz0, tz1), vec4<f32>(0.0)));
    let exit = min(min(max(tx0, tx1), max(ty0, ty1)), min(max(tz0, tz1), vec4<f32>(t_max))) * 1.0000004;
    let hit = (enter <= exit) & (kinds != vec4<u32>(0u));
    return select(vec4<f32>(F32_MAX), enter, hit);
}

// The four children's kinds (0 empty, 1–8 a leaf of that many triangles, KIND_INTERIOR).
const KIND_INTERIOR: u32 = 15u;
fn child_kinds(n: QuantizedNode) -> vec4<u32> {
    return vec4<u32>(n.grid.w >> 24u, n.grid.w >> 28u, n.q_hi_base.z >> 28u, n.q_hi_base.w >> 28u) & vec4<u32>(15u);
}

// What the traversal pushes for each child, from the node's two bases (bvh_quantized.rs): an
// interior child is the first interior node plus the interior children before it, a leaf
// LEAF_FLAG | first << 3 | (count − 1), its first triangle after the leaves before it. Empty
// slots are never pushed (intersect_children misses them), so their entries do not matter.
fn child_entries(n: QuantizedNode, kinds: vec4<u32>) -> vec4<u32> {
    let interior = kinds == vec4<u32>(KIND_INTERIOR);
    let ones = select(vec4<u32>(0u), vec4<u32>(1u), interior);
    let counts = select(kinds, vec4<u32>(0u), interior);
    // Exclusive prefix sums over the four slots.
    let node_before = vec4<u32>(0u, ones.x, ones.x + ones.y, ones.x + ones.y + ones.z);
    let tri_before = vec4<u32>(0u, counts.x, counts.x + counts.y, counts.x + counts.y + counts.z);
    let node = vec4<u32>(n.q_hi_base.z & 0x0fffffffu) + node_before;
    let first = vec4<u32>(n.q_hi_base.w & 0x0fffffffu) + tri_before;
    return select(vec4<u32>(LEAF_FLAG) | (first << vec4<u32>(3u)) | (counts - vec4<u32>(1u)), node, interior);
}

// Closest hit in (0, t_max), or tri = INVALID. With `any_hit` it returns the first hit found
// (its t is then -1: only `tri` means anything). Wide-BVH traversal: one node fetch tests
// four boxes; the ray visits the nearest child next and pushes the others far to near (a
// five-comparator sorting network, in selects: dynamic indexing of a vector spills it on SIMD
// backends). Each pushed entry keeps its entry distance beside it, and a pop skips those the
// ray would enter beyond its hit (with the slab test's widening): without this a popped
// subtree costs a node fetch, or a leaf its triangles, for nothing. It doubled the incoherent
// closest-hit rays/s of bench-rays (1.11 -> 2.26 M/s).
// An any-hit ray is the same traversal, ended at its first hit by emptying the stack (its t
// is set to -1 as well, so nothing is entered after). The earlier any-hit traversal, unsorted,
// without the distances and ended by a `return` from inside the loops, was half as fast on
// lavapipe (bench-rays any hit, diffuse 1.7 -> 3.3 M/s, shadow 2.0 -> 4.4 M/s): near-first
// order finds an occluder sooner, and the early return cost more than the sort.
// The pushes and the two pops are written out, not helpers taking the stack by pointer: those
// measured a third slower on lavapipe.
// The traversal stack: entries and their entry distances. Private globals, not locals of
// trace_ray: WGSL zero-initialises a local array at every call, a private one once per
// invocation, and a kernel that traces several rays zeroed it for each (PT samples/s
// +18%, BPT +22% on lavapipe). Entries at and above sp are never read, so what a previous ray left
// there does not matter. Two arrays rather than one of vec2 (entry, distance bits): that
// measured 2.5x slower on lavapipe.
var<private> traversal_stack: array<u32, TRAVERSAL_STACK>;
var<private> traversal_stack_t: array<f32, TRAVERSAL_STACK>;

fn trace_ray(org: vec3<f32>, dir: vec3<f32>, t_max_in: f32, any_hit: bool) -> Hit {
    let sh = ray_shear(dir);
    let inv_dir = safe_inverse(dir);
    var hit = Hit(t_max_in, 0.0, 0.0, INVALID);
    var sp = 0u;
    var entry = 0u;
    var live = true;
    // While-while (Aila & Laine 2009): interior nodes until this ray holds a leaf, then the
    // leaf. On SIMD backends the lanes then do node work together and leaf work together.
    loop {
        while live && (entry & LEAF_FLAG) == 0u {
            let n = bvh_node(entry);
            let kinds = child_kinds(n);
            let t = intersect_children(n, kinds, org, inv_dir, hit.t);
            let e = child_entries(n, kinds);
            var t0 = t.x;
            var t1 = t.y;
            var t2 = t.z;
            var t3 = t.w;
            var e0 = e.x;
            var e1 = e.y;
            var e2 = e.z;
            var e3 = e.w;
            {
                // (0,1) (2,3) (0,2) (1,3) (1,2): ascending entry distance.
                var c = t1 < t0;
                let a0 = select(t0, t1, c); t1 = select(t1, t0, c); t0 = a0;
                let b0 = select(e0, e1, c); e1 = select(e1, e0, c); e0 = b0;
                c = t3 < t2;
                let a2 = select(t2, t3, c); t3 = select(t3, t2, c); t2 = a2;
                let b2 = select(e2, e3, c); e3 = select(e3, e2, c); e2 = b2;
                c = t2 < t0;
                let a4 = select(t0, t2, c); t2 = select(t2, t0, c); t0 = a4;
                let b4 = select(e0, e2, c); e2 = select(e2, e0, c); e0 = b4;
                c = t3 < t1;
                let a5 = select(t1, t3, c); t3 = select(t3, t1, c); t1 = a5;
                let b5 = select(e1, e3, c); e3 = select(e3, e1, c); e1 = b5;
                c = t2 < t1;
                let a6 = select(t1, t2, c); t2 = select(t2, t1, c); t1 = a6;
                let b6 = select(e1, e2, c); e2 = select(e2, e1, c); e1 = b6;
            }
            if t3 < F32_MAX {
                traversal_stack[sp] = e3;
                traversal_stack_t[sp] = t3;
                sp += 1u;
            }
            if t2 < F32_MAX {
                traversal_stack[sp] = e2;
                traversal_stack_t[sp] = t2;
                sp += 1u;
            }
            if t1 < F32_MAX {
                traversal_stack[sp] = e1;
                traversal_stack_t[sp] = t1;
                sp += 1u;
            }
            if t0 < F32_MAX {
                entry = e0;
            } else {
                live = false;
                while sp > 0u {
                    sp -= 1u;
                    if traversal_stack_t[sp] <= hit.t * 1.0000004 {
                        entry = traversal_stack[sp];
                        live = true;
                        break;
                    }
                }
            }
        }
        if !live {
            break;
        }
        let first = (entry & ~LEAF_FLAG) >> 3u;
        let count = (entry & 7u) + 1u;
        for (var tri = first; tri < first + count; tri += 1u) {
            let v0 = tri_geometry_at(3u * tri).xyz;
            let v1 = tri_geometry_at(3u * tri + 1u).xyz;
            let v2 = tri_geometry_at(3u * tri + 2u).xyz;
            let r = intersect_triangle(org, sh, v0, v1, v2, hit.t);
            if r.x > 0.0 && !(HAS_ALPHA && alpha_passes(tri, r.yz, org, dir)) {
                hit = Hit(r.x, r.y, r.z, tri);
                if any_hit {
                    hit.t = -1.0;
                    sp = 0u;
                    break;
                }
            }
        }
        live = false;
        while sp > 0u {
            sp -= 1u;
            if traversal_stack_t[sp] <= hit.t * 1.0000004 {
                entry = traversal_stack[sp];
                live = true;
                break;
            }
        }
        if !live {
            break;
        }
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
    offset_scale: vec3<f32>, // the triangle's ray-offset scales (offset_ray_origin)
}

fn surface_at(hit: Hit) -> SurfacePoint {
    let g0 = tri_geometry_at(3u * hit.tri);
    let g1 = tri_geometry_at(3u * hit.tri + 1u);
    let g2 = tri_geometry_at(3u * hit.tri + 2u);
    let b0 = 1.0 - hit.b1 - hit.b2;
    // Barycentric interpolation is more accurate than org + t·dir far from the origin.
    let p = b0 * g0.xyz + hit.b1 * g1.xyz + hit.b2 * g2.xyz;
    let c = cross(g1.xyz - g0.xyz, g2.xyz - g0.xyz);
    let len = length(c);
    let ng = c / max(len, 1e-30);
    let nn = tri_normals_at(hit.tri);
    var ns = b0 * oct_decode(nn.x) + hit.b1 * oct_decode(nn.y) + hit.b2 * oct_decode(nn.z);
    let ns_len = length(ns);
    ns = select(ng, ns / ns_len, ns_len > 1e-6);
    let material = bitcast<u32>(g0.w);
    let b = vec2<f32>(hit.b1, hit.b2);
    if HAS_NORMAL_MAPS {
        ns = normal_mapped(material, hit.tri, b, ns);
    }
    ns = select(-ns, ns, dot(ns, ng) >= 0.0);
    return SurfacePoint(p, ng, ns, material, bitcast<u32>(g1.w), 0.5 * len, b,
        offset_scale_decode(bitcast<u32>(g2.w)));
}

// The ray-offset scales of triangle `tri` (offset_ray_origin in intersect.wgsl).
fn triangle_offset_scale(tri: u32) -> vec3<f32> {
    return offset_scale_decode(bitcast<u32>(tri_geometry_at(3u * tri + 2u).w));
}

// The material index of triangle `tri`.
fn triangle_material(tri: u32) -> u32 {
    return bitcast<u32>(tri_geometry_at(3u * tri).w);
}

// The light that u in [0, 1) picks, with its pick probability (load_light(i).radiance.w), in
// O(1): column ⌊u·n⌋ of the alias table, then its light or its alias by the fraction.
fn pick_light(u: f32) -> u32 {
    let x = u * f32(params.light_count);
    let i = min(u32(x), params.light_count - 1u);
    let column = light_alias_at(i);
    return select(column.y, i, x - f32(i) < bitcast<f32>(column.x));
}
