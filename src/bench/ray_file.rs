//! The ray file of `bidir bench-rays --save-rays FILE`: the three ray sets, so any other
//! tracer can replay exactly the rays that were timed.
//!
//! # Layout (version 1)
//!
//! Little-endian throughout. A 32-byte header:
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0  | 8 | magic, the ASCII bytes `BIDIRRAY` |
//! | 8  | 4 | version, u32 = 1 |
//! | 12 | 4 | number of sets, u32 = 3 |
//! | 16 | 4 | rays in the primary set, u32 |
//! | 20 | 4 | rays in the diffuse set, u32 |
//! | 24 | 4 | rays in the shadow set, u32 |
//! | 28 | 4 | bytes per ray, u32 = 32 |
//!
//! then the rays of the primary, the diffuse and the shadow set, one after the other, 32
//! bytes each: 8 f32, origin x y z, t_min (= 0), direction x y z (unit length), t_max. A
//! query accepts hits at t in (t_min, t_max); t_max is `f32::MAX` (3.4028235e38) for the
//! primary and diffuse rays and just short of the light for shadow rays. The file is
//! exactly 32 + 32 × (total rays) bytes.

use super::ray_sets::{Ray, RaySets, SetKind};
use anyhow::{Context, Result, bail};
use std::io::Write;
use std::path::Path;

pub const MAGIC: &[u8; 8] = b"BIDIRRAY";
pub const VERSION: u32 = 1;
pub const HEADER_BYTES: usize = 32;
pub const RAY_BYTES: usize = 32;

/// The bytes of the file for `sets`.
pub fn encode(sets: &RaySets) -> Vec<u8> {
    let total: usize = SetKind::ALL.iter().map(|&k| sets.get(k).len()).sum();
    let mut out = Vec::with_capacity(HEADER_BYTES + RAY_BYTES * total);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(SetKind::ALL.len() as u32).to_le_bytes());
    for k in SetKind::ALL {
        out.extend_from_slice(&(sets.get(k).len() as u32).to_le_bytes());
    }
    out.extend_from_slice(&(RAY_BYTES as u32).to_le_bytes());
    for k in SetKind::ALL {
        for r in sets.get(k) {
            for f in r
                .origin
                .iter()
                .chain([&r.t_min])
                .chain(&r.dir)
                .chain([&r.t_max])
            {
                out.extend_from_slice(&f.to_le_bytes());
            }
        }
    }
    out
}

/// Parses the bytes of a ray file; the error says what is wrong with them.
pub fn decode(bytes: &[u8]) -> Result<RaySets> {
    if bytes.len() < HEADER_BYTES {
        bail!(
            "{} bytes is shorter than the {HEADER_BYTES}-byte header",
            bytes.len()
        );
    }
    if &bytes[..8] != MAGIC {
        bail!("not a bidir ray file (the magic is not BIDIRRAY)");
    }
    let word = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
    if word(8) != VERSION {
        bail!("ray file version {} (this build reads {VERSION})", word(8));
    }
    if word(12) != 3 {
        bail!("{} sets (version 1 has 3)", word(12));
    }
    if word(28) != RAY_BYTES as u32 {
        bail!("{} bytes per ray (version 1 has {RAY_BYTES})", word(28));
    }
    let counts = [word(16), word(20), word(24)].map(|c| c as usize);
    let expected = HEADER_BYTES as u64 + RAY_BYTES as u64 * counts.iter().sum::<usize>() as u64;
    if bytes.len() as u64 != expected {
        bail!(
            "the header's counts {counts:?} need {expected} bytes, the file has {}",
            bytes.len()
        );
    }
    let mut rays = bytes[HEADER_BYTES..].chunks_exact(RAY_BYTES).map(|c| {
        let f = |i: usize| f32::from_le_bytes(c[4 * i..4 * i + 4].try_into().expect("4 bytes"));
        Ray {
            origin: [f(0), f(1), f(2)],
            t_min: f(3),
            dir: [f(4), f(5), f(6)],
            t_max: f(7),
        }
    });
    let mut take = |n: usize| rays.by_ref().take(n).collect::<Vec<_>>();
    Ok(RaySets {
        primary: take(counts[0]),
        diffuse: take(counts[1]),
        shadow: take(counts[2]),
    })
}

pub fn write(path: &Path, sets: &RaySets) -> Result<()> {
    let mut f =
        std::fs::File::create(path).with_context(|| format!("writing {}", path.display()))?;
    f.write_all(&encode(sets))
        .with_context(|| format!("writing {}", path.display()))
}

pub fn read(path: &Path) -> Result<RaySets> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    decode(&bytes).with_context(|| format!("reading the ray file {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(k: f32) -> Ray {
        Ray {
            origin: [k, -k, 0.5 * k],
            t_min: 0.0,
            dir: [0.0, 0.6, -0.8],
            t_max: if k > 2.0 { 10.0 * k } else { f32::MAX },
        }
    }

    #[test]
    fn round_trip_keeps_every_ray_and_the_documented_layout() {
        let sets = RaySets {
            primary: (0..5).map(|k| ray(k as f32)).collect(),
            diffuse: (0..3).map(|k| ray(k as f32 + 0.25)).collect(),
            shadow: vec![ray(7.0)],
        };
        let bytes = encode(&sets);
        assert_eq!(bytes.len(), 32 + 32 * 9);
        assert_eq!(&bytes[..8], b"BIDIRRAY");
        assert_eq!(bytes[8..12], 1u32.to_le_bytes());
        assert_eq!(bytes[16..20], 5u32.to_le_bytes());
        assert_eq!(bytes[24..28], 1u32.to_le_bytes());
        // The last ray is the shadow ray: its t_max is the file's last f32.
        assert_eq!(bytes[bytes.len() - 4..], 70.0f32.to_le_bytes());
        // The first ray's direction starts at byte 32 + 16.
        assert_eq!(bytes[52..56], 0.6f32.to_le_bytes());
        assert_eq!(decode(&bytes).unwrap(), sets);

        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rays.bin");
        write(&path, &sets).unwrap();
        assert_eq!(read(&path).unwrap(), sets);
    }

    #[test]
    fn damaged_files_are_errors_that_say_why() {
        let sets = RaySets {
            primary: vec![ray(1.0); 2],
            ..Default::default()
        };
        let good = encode(&sets);
        let err = |b: &[u8]| format!("{:#}", decode(b).unwrap_err());
        assert!(err(&good[..good.len() - 1]).contains("need 96 bytes"));
        assert!(err(&good[..10]).contains("header"));
        let mut bad = good.clone();
        bad[0] = b'X';
        assert!(err(&bad).contains("magic"));
        let mut bad = good.clone();
        bad[8] = 2;
        assert!(err(&bad).contains("version 2"));
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("none.bin");
        assert!(format!("{:#}", read(&missing).unwrap_err()).contains("none.bin"));
    }
}
