//! Merging independent renders of one scene (different seeds) into one image: the
//! spp-weighted mean, which is exactly what a single render with all the samples would have
//! accumulated. This is how a render outgrows one machine: one seed per batch task, then
//! `bidir merge`.

use super::{ImageRgb, RenderMetadata};
use anyhow::{Result, bail};

/// One input: its name (for errors), its pixels and the metadata from its EXR header.
pub struct MergeInput {
    pub name: String,
    pub image: ImageRgb,
    pub meta: Option<RenderMetadata>,
}

/// The spp-weighted mean of `inputs`. They must have the same size, scene and max depth,
/// distinct seeds (equal seeds are the same samples, not independent ones) and a positive
/// spp each. Different algorithms may be merged (each is an unbiased estimate of the same
/// image); the result then names them all.
pub fn merge(inputs: &[MergeInput]) -> Result<(ImageRgb, RenderMetadata)> {
    let Some(first) = inputs.first() else {
        bail!("nothing to merge");
    };
    let mut metas = Vec::with_capacity(inputs.len());
    for input in inputs {
        let Some(meta) = &input.meta else {
            bail!(
                "{}: no bidir.spp in the EXR header, so its weight is unknown (only EXRs written by `bidir render` can be merged)",
                input.name
            );
        };
        if meta.spp == 0 {
            bail!("{}: the header says 0 spp", input.name);
        }
        if (input.image.width, input.image.height) != (first.image.width, first.image.height) {
            bail!(
                "{} is {}×{}, but {} is {}×{}",
                input.name,
                input.image.width,
                input.image.height,
                first.name,
                first.image.width,
                first.image.height
            );
        }
        metas.push((input.name.as_str(), meta));
    }
    let (first_name, first_meta) = metas[0];
    let mut seeds: Vec<u32> = Vec::new();
    for (name, meta) in &metas {
        if meta.scene != first_meta.scene || meta.max_depth != first_meta.max_depth {
            bail!(
                "{name} renders scene '{}' at max depth {}, but {first_name} renders '{}' at max depth {}",
                meta.scene,
                meta.max_depth,
                first_meta.scene,
                first_meta.max_depth
            );
        }
        let own = if meta.merged_seeds.is_empty() {
            vec![meta.seed]
        } else {
            meta.merged_seeds.clone()
        };
        for s in own {
            if seeds.contains(&s) {
                bail!(
                    "{name}: seed {s} appears twice; renders with the same seed hold the same samples and must not be merged"
                );
            }
            seeds.push(s);
        }
    }
    let total: u64 = metas.iter().map(|(_, m)| m.spp as u64).sum();
    if total > u32::MAX as u64 {
        bail!("the merged sample count {total} does not fit the header's 32 bits");
    }
    let mut sum = vec![[0.0f64; 3]; first.image.pixels.len()];
    for (input, (_, meta)) in inputs.iter().zip(&metas) {
        let w = meta.spp as f64;
        for (acc, p) in sum.iter_mut().zip(&input.image.pixels) {
            for c in 0..3 {
                acc[c] += w * p[c] as f64;
            }
        }
    }
    let pixels = sum
        .iter()
        .map(|acc| acc.map(|v| (v / total as f64) as f32))
        .collect();
    let mut algorithms: Vec<&str> = Vec::new();
    for (_, m) in &metas {
        if !algorithms.contains(&m.algorithm.as_str()) {
            algorithms.push(&m.algorithm);
        }
    }
    let meta = RenderMetadata {
        spp: total as u32,
        seed: seeds[0],
        algorithm: algorithms.join("+"),
        scene: first_meta.scene.clone(),
        max_depth: first_meta.max_depth,
        merged_seeds: seeds,
    };
    Ok((
        ImageRgb {
            width: first.image.width,
            height: first.image.height,
            pixels,
        },
        meta,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(name: &str, value: f32, spp: u32, seed: u32) -> MergeInput {
        MergeInput {
            name: name.into(),
            image: ImageRgb {
                width: 2,
                height: 1,
                pixels: vec![[value; 3], [2.0 * value; 3]],
            },
            meta: Some(RenderMetadata {
                spp,
                seed,
                algorithm: "bpt".into(),
                scene: "box".into(),
                max_depth: 8,
                merged_seeds: Vec::new(),
            }),
        }
    }

    #[test]
    fn weights_by_spp_and_records_the_seeds() {
        let (img, meta) = merge(&[input("a", 1.0, 1, 0), input("b", 4.0, 3, 1)]).unwrap();
        assert_eq!(img.pixels[0], [3.25; 3]);
        assert_eq!(img.pixels[1], [6.5; 3]);
        assert_eq!(meta.spp, 4);
        assert_eq!(meta.merged_seeds, vec![0, 1]);
        assert_eq!(meta.algorithm, "bpt");
    }

    #[test]
    fn refuses_what_cannot_be_averaged() {
        let same_seed = merge(&[input("a", 1.0, 1, 5), input("b", 1.0, 1, 5)]);
        assert!(same_seed.unwrap_err().to_string().contains("seed 5"));
        let mut other = input("b", 1.0, 1, 2);
        other.meta.as_mut().unwrap().max_depth = 4;
        let e = merge(&[input("a", 1.0, 1, 1), other])
            .unwrap_err()
            .to_string();
        assert!(e.contains("max depth"), "{e}");
        let mut no_meta = input("c", 1.0, 1, 3);
        no_meta.meta = None;
        let e = merge(&[input("a", 1.0, 1, 1), no_meta])
            .unwrap_err()
            .to_string();
        assert!(e.contains("c: no bidir.spp"), "{e}");
        let mut small = input("d", 1.0, 1, 4);
        small.image.width = 1;
        small.image.pixels.pop();
        assert!(merge(&[input("a", 1.0, 1, 1), small]).is_err());
        assert!(merge(&[]).is_err());
    }
}
