//! Rough transmission in every technique: PT, LT and BPT converge to the same image on a box
//! with a rough glass sphere (refracting, smooth shading normals), a rough thin-walled panel
//! and a partly transmitting metallic-roughness sphere. Every path there can be sampled by
//! every technique, so all pixels are compared. Connections, next-event estimation and splats
//! must cross the transmitting surfaces with the adjoint BSDF, or the techniques disagree.

use crate::convergence::{assert_pt_lt_and_bpt_agree, diffuse_box};
use crate::scenes;
use bidir::scene::{BsdfKind, Material, Scene};
use glam::Vec3;

fn rough_glass(roughness: f32, thin_walled: bool, tint: Vec3) -> Material {
    Material {
        roughness,
        thin_walled,
        ..scenes::material(BsdfKind::RoughDielectric, tint, Vec3::ZERO)
    }
}

/// The diffuse box of the convergence tests, its sphere turned into rough glass, with a rough
/// thin panel in front of the left wall and a small sphere that transmits 60% of its
/// dielectric share.
pub fn transmission_box() -> Scene {
    let mut scene = diffuse_box();
    let sphere = 5;
    assert_eq!(scene.materials[sphere].kind, BsdfKind::Lambert);
    scene.materials[sphere] = rough_glass(0.5, false, Vec3::ONE);
    let panel = scene.materials.len() as u32;
    scene
        .materials
        .push(rough_glass(0.4, true, Vec3::new(0.9, 0.8, 0.6)));
    scenes::add_triangles(
        &mut scene,
        scenes::quad(
            Vec3::new(-0.95, -1.0, 0.35),
            Vec3::new(0.7, 0.0, -0.2),
            Vec3::new(0.0, 1.2, 0.0),
        ),
        panel,
    );
    let mixed = scene.materials.len() as u32;
    scene.materials.push(Material {
        roughness: 0.3,
        metallic: 0.1,
        transmission: 0.6,
        ..scenes::material(
            BsdfKind::MetallicRoughness,
            Vec3::new(0.8, 0.9, 0.7),
            Vec3::ZERO,
        )
    });
    scenes::add_triangles(
        &mut scene,
        scenes::icosphere(Vec3::new(0.6, -0.75, 0.45), 0.25, 1, false),
        mixed,
    );
    scene
}

#[test]
fn pt_lt_and_bpt_agree_through_rough_transmission() {
    assert_pt_lt_and_bpt_agree(&transmission_box(), 24, 6);
}
