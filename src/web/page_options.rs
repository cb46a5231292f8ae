//! What the page's address asks for: `index.html?spp=N&width=W&height=H&algo=pt|lt|bpt&seed=S`
//! (and `depth=D`, `sampler=sobol|independent`). With `spp` the page renders exactly N samples per pixel, then publishes
//! the image (`window.bidirImage`) and says so in its title; without, it renders until
//! stopped, as the native viewer does. Unknown keys are left alone (a host may add its own).

use crate::render::{Algorithm, Sampler};

/// The largest image side the page accepts.
pub const MAX_SIDE: u32 = 8192;

#[derive(Clone, Debug, PartialEq)]
pub struct PageOptions {
    /// Samples per pixel to stop at; None renders on.
    pub spp: Option<u32>,
    pub width: u32,
    pub height: u32,
    pub algorithm: Algorithm,
    pub seed: u32,
    pub max_depth: u32,
    pub sampler: Sampler,
}

impl Default for PageOptions {
    fn default() -> Self {
        PageOptions {
            spp: None,
            width: 256,
            height: 256,
            algorithm: Algorithm::Bpt,
            seed: 0,
            max_depth: 8,
            sampler: Sampler::default(),
        }
    }
}

impl PageOptions {
    /// Reads a query string (with or without its leading `?`). A key that is known but whose
    /// value is not is an error naming both.
    pub fn parse(query: &str) -> Result<PageOptions, String> {
        let mut o = PageOptions::default();
        for pair in query.trim_start_matches('?').split('&') {
            if pair.is_empty() {
                continue;
            }
            let (key, value) = pair.split_once('=').unwrap_or((pair, ""));
            let number = |lo: u32, hi: u32| -> Result<u32, String> {
                value
                    .parse::<u32>()
                    .ok()
                    .filter(|v| (lo..=hi).contains(v))
                    .ok_or_else(|| {
                        format!("the page address has {key}={value}: expected a whole number from {lo} to {hi}")
                    })
            };
            match key {
                "spp" => o.spp = Some(number(1, 1 << 20)?),
                "width" => o.width = number(1, MAX_SIDE)?,
                "height" => o.height = number(1, MAX_SIDE)?,
                "seed" => o.seed = number(0, u32::MAX)?,
                "depth" => o.max_depth = number(1, 64)?,
                "algo" => {
                    o.algorithm = match value.to_ascii_lowercase().as_str() {
                        "pt" => Algorithm::Pt,
                        "lt" => Algorithm::Lt,
                        "bpt" => Algorithm::Bpt,
                        _ => {
                            return Err(format!(
                                "the page address has algo={value}: expected pt, lt or bpt"
                            ));
                        }
                    }
                }
                "sampler" => {
                    o.sampler = match value.to_ascii_lowercase().as_str() {
                        "sobol" => Sampler::Sobol,
                        "independent" => Sampler::Independent,
                        _ => {
                            return Err(format!(
                                "the page address has sampler={value}: expected sobol or independent"
                            ));
                        }
                    }
                }
                _ => {}
            }
        }
        Ok(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_automation_parameters_are_read() {
        let o = PageOptions::parse(
            "?spp=64&width=128&height=96&algo=PT&seed=7&depth=5&sampler=independent",
        )
        .unwrap();
        assert_eq!(
            o,
            PageOptions {
                spp: Some(64),
                width: 128,
                height: 96,
                algorithm: Algorithm::Pt,
                seed: 7,
                max_depth: 5,
                sampler: Sampler::Independent,
            }
        );
        assert_eq!(PageOptions::parse("").unwrap(), PageOptions::default());
        assert_eq!(
            PageOptions::parse("?utm=x&&algo=lt").unwrap().algorithm,
            Algorithm::Lt
        );
    }

    #[test]
    fn bad_values_are_errors_that_name_the_key() {
        for (q, word) in [
            ("?spp=0", "spp=0"),
            ("?width=huge", "width=huge"),
            ("?height=9000", "height=9000"),
            ("?algo=mlt", "algo=mlt"),
            ("?seed=-1", "seed=-1"),
            ("?sampler=halton", "sampler=halton"),
        ] {
            let e = PageOptions::parse(q).unwrap_err();
            assert!(e.contains(word), "{q}: {e}");
        }
    }
}
