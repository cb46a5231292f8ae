//! The glTF node hierarchy walked into world transforms, for the importer (a child module of
//! `gltf_import.rs`): pre-order, parent · child, refusing cycles, non-finite transforms and
//! hierarchies that instance more than [`MAX_NODE_INSTANCES`] nodes.

use super::{MAX_NODE_INSTANCES, Res, quoted};
use glam::{Mat4, Quat};

/// Visits the node trees from `roots` in pre-order with world transforms parent * child,
/// refusing cycles, non-finite transforms and more than [`MAX_NODE_INSTANCES`] visits.
pub(super) fn traverse(
    nodes: &[gltf::Node],
    roots: &[usize],
    visit: &mut dyn FnMut(&gltf::Node, Mat4, &str) -> Res<()>,
) -> Res<()> {
    enum Step {
        Enter(usize, Mat4),
        Exit(usize),
    }
    let mut on_path = vec![false; nodes.len()];
    let mut stack: Vec<Step> = roots
        .iter()
        .rev()
        .map(|&i| Step::Enter(i, Mat4::IDENTITY))
        .collect();
    let mut visited = 0usize;
    while let Some(step) = stack.pop() {
        let (i, parent) = match step {
            Step::Exit(i) => {
                on_path[i] = false;
                continue;
            }
            Step::Enter(i, parent) => (i, parent),
        };
        let node = &nodes[i];
        let what = quoted(node.name(), "node", i);
        if on_path[i] {
            return Err(format!("{what}: the node hierarchy has a cycle"));
        }
        visited += 1;
        if visited > MAX_NODE_INSTANCES {
            return Err("the node hierarchy is too large".into());
        }
        let world = parent * local_transform(node);
        if !world.is_finite() {
            return Err(format!("{what}: the world transform is not finite"));
        }
        visit(node, world, &what)?;
        on_path[i] = true;
        stack.push(Step::Exit(i));
        let children: Vec<usize> = node.children().map(|c| c.index()).collect();
        stack.extend(children.into_iter().rev().map(|c| Step::Enter(c, world)));
    }
    Ok(())
}

/// The node's local transform; a non-unit quaternion is normalised (zero -> identity).
fn local_transform(node: &gltf::Node) -> Mat4 {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let q = Quat::from_array(rotation);
            let q = if q.length_squared() > 0.0 {
                q.normalize()
            } else {
                Quat::IDENTITY
            };
            Mat4::from_scale_rotation_translation(scale.into(), q, translation.into())
        }
    }
}
