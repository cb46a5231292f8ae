//! Scenes built in code for the GPU tests: icospheres, quads and a camera.

use bidir::scene::{Aabb, BsdfKind, Camera, Material, PunctualLight, Scene, Triangle};
use glam::{Mat4, Vec3};

pub fn material(kind: BsdfKind, base: Vec3, emission: Vec3) -> Material {
    Material {
        emission,
        ..Material::new(&format!("{kind:?}"), kind, base)
    }
}

/// An icosphere with `subdivisions` levels (20·4^s faces), as triangles with outward (or,
/// with `inward`, inward) counter-clockwise winding.
pub fn icosphere(centre: Vec3, radius: f32, subdivisions: u32, inward: bool) -> Vec<[Vec3; 3]> {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let v: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let f = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut tris: Vec<[Vec3; 3]> = f.iter().map(|t| [v[t[0]], v[t[1]], v[t[2]]]).collect();
    for _ in 0..subdivisions {
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let ab = ((a + b) * 0.5).normalize();
            let bc = ((b + c) * 0.5).normalize();
            let ca = ((c + a) * 0.5).normalize();
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    tris.into_iter()
        .map(|[a, b, c]| {
            let [a, b, c] = [a, b, c].map(|p| centre + radius * p);
            if inward { [a, c, b] } else { [a, b, c] }
        })
        .collect()
}

/// A camera at `eye` looking at `target` with +Y up.
pub fn camera(eye: Vec3, target: Vec3, yfov: f32) -> Camera {
    let view = Mat4::look_at_rh(eye, target, Vec3::Y);
    Camera {
        name: "test".into(),
        camera_to_world: view.inverse(),
        yfov,
    }
}

/// Builds a scene from groups of triangles, each with a material; normals are flat.
pub fn build(
    groups: Vec<(Vec<[Vec3; 3]>, Material)>,
    lights: Vec<PunctualLight>,
    camera: Camera,
    background: Option<Vec3>,
) -> Scene {
    let mut s = Scene {
        name: "test".into(),
        positions: Vec::new(),
        normals: Vec::new(),
        triangles: Vec::new(),
        attributes: Vec::new(),
        tangents: Vec::new(),
        materials: Vec::new(),
        textures: Vec::new(),
        lights,
        camera,
        background,
        environment: None,
        bounds: Aabb::EMPTY,
    };
    for (tris, m) in groups {
        let mi = s.materials.len() as u32;
        s.materials.push(m);
        add_triangles(&mut s, tris, mi);
    }
    s
}

/// Appends triangles of material `material` with flat normals (zero for degenerate ones).
pub fn add_triangles(s: &mut Scene, tris: Vec<[Vec3; 3]>, material: u32) {
    for [a, b, c] in tris {
        let n = (b - a).cross(c - a).normalize_or_zero();
        let base = s.positions.len() as u32;
        for p in [a, b, c] {
            s.positions.push(p);
            s.normals.push(n);
            s.bounds.grow(p);
        }
        s.triangles.push(Triangle {
            indices: [base, base + 1, base + 2],
            material,
        });
    }
}

/// A quad (two triangles) with corners p, p+u, p+u+v, p+v; front face along u × v.
pub fn quad(p: Vec3, u: Vec3, v: Vec3) -> Vec<[Vec3; 3]> {
    vec![[p, p + u, p + u + v], [p, p + u + v, p + v]]
}

/// Gives the triangles of material `material` the smooth normals of a sphere around
/// `centre`, so shading normals differ from the geometric ones (by up to the facet angle).
pub fn smooth_sphere_normals(scene: &mut Scene, material: u32, centre: Vec3) {
    for t in &scene.triangles {
        if t.material == material {
            for i in t.indices {
                scene.normals[i as usize] = (scene.positions[i as usize] - centre).normalize();
            }
        }
    }
}
