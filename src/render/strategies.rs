//! The strategy images: which (s,t) techniques are accumulated on their own (path lengths
//! k = 2..5, as in the pyramid of Veach's thesis, fig. 10.3), their order in the GPU buffers
//! (strategies.wgsl uses the same index), and the pyramid layout of the overview PNG.

use crate::image::io::ImageRgb;

/// One technique: s light vertices and t eye vertices (the camera counts as one), a path of
/// k = s + t − 1 segments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Technique {
    pub s: u32,
    pub t: u32,
}

impl Technique {
    pub const MIN_K: u32 = 2;
    pub const MAX_K: u32 = 5;
    /// Techniques for k = 2..5: 3 + 4 + 5 + 6.
    pub const COUNT: u32 = 18;

    /// Path length in segments.
    pub fn k(self) -> u32 {
        self.s + self.t - 1
    }

    /// Index in the strategy buffers: (k − 2)(k + 3)/2 + s.
    pub fn index(self) -> u32 {
        let k = self.k();
        (k - 2) * (k + 3) / 2 + self.s
    }

    /// Every technique with a strategy image, by k, then s.
    pub fn all() -> impl Iterator<Item = Technique> {
        (Self::MIN_K..=Self::MAX_K)
            .flat_map(|k| (0..=k).map(move |s| Technique { s, t: k + 1 - s }))
    }

    /// File stem, e.g. `k3_s1_t3`.
    pub fn stem(self) -> String {
        format!("k{}_s{}_t{}", self.k(), self.s, self.t)
    }
}

/// Which techniques a renderer accumulates on their own, besides the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StrategyImages {
    Off,
    /// Every technique of path lengths 2..5 (`bidir render --strategies`).
    All,
    /// The k + 1 techniques of one path length (the viewer's strategy view): 6 images at
    /// most, so they fit beside a 512² image where all 18 would not.
    PathLength(u32),
}

impl StrategyImages {
    /// The recorded techniques, in buffer order (contiguous in [`Technique::index`]).
    pub fn techniques(self) -> Vec<Technique> {
        match self {
            StrategyImages::Off => Vec::new(),
            StrategyImages::All => Technique::all().collect(),
            StrategyImages::PathLength(k) => Technique::all().filter(|t| t.k() == k).collect(),
        }
    }
}

/// Lays the technique images out as Veach's pyramid: one row per k (k = 2 at the top), the
/// row's k + 1 images side by side, centred, s increasing to the right. `gap` pixels of black
/// separate the tiles.
pub fn pyramid(images: &[(Technique, ImageRgb)], gap: usize) -> ImageRgb {
    let Some((_, first)) = images.first() else {
        return ImageRgb::new(1, 1);
    };
    let (w, h) = (first.width, first.height);
    let max_row = (Technique::MAX_K + 1) as usize;
    let width = max_row * w + (max_row + 1) * gap;
    let rows = (Technique::MAX_K - Technique::MIN_K + 1) as usize;
    let height = rows * h + (rows + 1) * gap;
    let mut out = ImageRgb::new(width, height);
    for (tech, img) in images {
        let row = (tech.k() - Technique::MIN_K) as usize;
        let in_row = (tech.k() + 1) as usize;
        let row_width = in_row * w + (in_row - 1) * gap;
        let x0 = (width - row_width) / 2 + tech.s as usize * (w + gap);
        let y0 = gap + row * (h + gap);
        for y in 0..h {
            for x in 0..w {
                out.set(x0 + x, y0 + y, img.get(x, y));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_are_dense_and_ordered() {
        let all: Vec<Technique> = Technique::all().collect();
        assert_eq!(all.len() as u32, Technique::COUNT);
        for (i, t) in all.iter().enumerate() {
            assert_eq!(t.index() as usize, i, "{t:?}");
            assert!(t.t >= 1);
        }
        assert_eq!(all[0], Technique { s: 0, t: 3 });
        assert_eq!(all[17], Technique { s: 5, t: 1 });
    }

    #[test]
    fn one_path_length_records_a_contiguous_index_range() {
        assert!(StrategyImages::Off.techniques().is_empty());
        assert_eq!(
            StrategyImages::All.techniques().len() as u32,
            Technique::COUNT
        );
        for k in Technique::MIN_K..=Technique::MAX_K {
            let ts = StrategyImages::PathLength(k).techniques();
            assert_eq!(ts.len() as u32, k + 1);
            for (i, t) in ts.iter().enumerate() {
                assert_eq!((t.k(), t.s), (k, i as u32));
                assert_eq!(t.index(), ts[0].index() + i as u32);
            }
        }
        assert!(StrategyImages::PathLength(9).techniques().is_empty());
    }

    #[test]
    fn pyramid_places_each_tile_in_its_row() {
        let tile = |v: f32| {
            let mut img = ImageRgb::new(2, 2);
            for y in 0..2 {
                for x in 0..2 {
                    img.set(x, y, [v; 3]);
                }
            }
            img
        };
        let images: Vec<_> = Technique::all()
            .map(|t| (t, tile(1.0 + t.index() as f32)))
            .collect();
        let p = pyramid(&images, 1);
        assert_eq!((p.width, p.height), (6 * 2 + 7, 4 * 2 + 5));
        // k = 5 fills the bottom row; its s = 0 tile starts at x = 1.
        assert_eq!(p.get(1, 1 + 3 * 3), [13.0; 3]);
        // k = 2 is centred: 3 tiles of width 2 with gaps in a row of width 19.
        let row_width = 3 * 2 + 2;
        assert_eq!(p.get((19 - row_width) / 2, 1), [1.0; 3]);
        assert_eq!(p.get(0, 0), [0.0; 3]);
    }
}
