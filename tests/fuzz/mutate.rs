//! Mutations of glTF and GLB bytes: structured ones on the JSON (the GLB's JSON chunk is
//! mutated and the container rebuilt around the same BIN chunk), then raw byte ones.

use proptest::prelude::*;
use serde_json::{Value, json};

/// Numbers that break careless arithmetic: zero, one past the end, sign, 32-bit and 53-bit
/// edges, non-integers, values past f32, and every glTF component type (and one invalid).
const EVIL: &[f64] = &[
    0.0,
    1.0,
    -1.0,
    2.0,
    3.0,
    4.0,
    12.0,
    255.0,
    65535.0,
    4294967295.0,
    4294967296.0,
    2147483648.0,
    9007199254740992.0,
    1e300,
    -1e30,
    0.5,
    1e39,
    5120.0,
    5121.0,
    5122.0,
    5123.0,
    5125.0,
    5126.0,
    5130.0,
];

#[derive(Clone, Debug)]
pub enum Mutation {
    /// The k-th number of the document (mod the count) becomes EVIL[v].
    Number(usize, usize),
    /// The k-th object loses one of its keys.
    RemoveKey(usize, usize),
    /// The k-th value becomes another type.
    Retype(usize, usize),
    /// nodes[a] gets node b as a child (cycles, two parents, self-parents).
    Child(usize, usize),
    /// One accessor gets a huge count, or another componentType or type.
    Accessor(usize, usize),
    /// One buffer view gets a huge or misaligned offset, length or stride.
    View(usize, usize),
    /// Buffers removed, emptied, or pointed at missing or escaping files.
    Buffer(usize),
    /// A scene lists node a `n` times (instancing amplification).
    Instances(usize, usize),
    /// Raw byte edits after serialisation.
    FlipBit(usize, u8),
    SetByte(usize, u8),
    /// Keep this fraction (per 1000) of the bytes.
    Truncate(u16),
    Insert(usize, Vec<u8>),
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    let k = || 0usize..10_000;
    prop_oneof![
        4 => (k(), 0..EVIL.len()).prop_map(|(a, b)| Mutation::Number(a, b)),
        1 => (k(), k()).prop_map(|(a, b)| Mutation::RemoveKey(a, b)),
        1 => (k(), 0usize..5).prop_map(|(a, b)| Mutation::Retype(a, b)),
        1 => (0usize..8, 0usize..8).prop_map(|(a, b)| Mutation::Child(a, b)),
        2 => (k(), 0usize..12).prop_map(|(a, b)| Mutation::Accessor(a, b)),
        2 => (k(), 0usize..8).prop_map(|(a, b)| Mutation::View(a, b)),
        1 => (0usize..7).prop_map(Mutation::Buffer),
        1 => (0usize..8, 1usize..2000).prop_map(|(a, n)| Mutation::Instances(a, n)),
        2 => (k(), 0u8..8).prop_map(|(a, b)| Mutation::FlipBit(a, b)),
        1 => (k(), any::<u8>()).prop_map(|(a, b)| Mutation::SetByte(a, b)),
        1 => (0u16..1000).prop_map(Mutation::Truncate),
        1 => (k(), prop::collection::vec(any::<u8>(), 1..8)).prop_map(|(a, b)| Mutation::Insert(a, b)),
    ]
}

/// Applies the mutations: the structured ones first, to the parsed JSON, then the raw ones.
pub fn apply(bytes: &[u8], muts: &[Mutation]) -> Vec<u8> {
    let (json, bin) = split(bytes);
    let mut out = match serde_json::from_slice::<Value>(json) {
        Ok(mut doc) => {
            for m in muts {
                structured(&mut doc, m);
            }
            let text = doc.to_string().into_bytes();
            match bin {
                Some(bin) => super::seeds::glb(&doc, bin),
                None => text,
            }
        }
        Err(_) => bytes.to_vec(),
    };
    for m in muts {
        raw(&mut out, m);
    }
    out
}

/// A GLB's JSON and BIN chunks, or the whole file as JSON.
fn split(bytes: &[u8]) -> (&[u8], Option<&[u8]>) {
    if !bytes.starts_with(b"glTF") || bytes.len() < 20 {
        return (bytes, None);
    }
    let u = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as usize;
    let jlen = u(12);
    let json = &bytes[20..20 + jlen];
    let bin = bytes.get(20 + jlen + 8..);
    (json, bin)
}

/// The k-th (mod count) node of the tree, pre-order, that `pick` accepts.
fn nth<'a>(v: &'a mut Value, k: usize, pick: &dyn Fn(&Value) -> bool) -> Option<&'a mut Value> {
    fn count(v: &Value, pick: &dyn Fn(&Value) -> bool) -> usize {
        let here = usize::from(pick(v));
        here + match v {
            Value::Array(a) => a.iter().map(|x| count(x, pick)).sum(),
            Value::Object(o) => o.values().map(|x| count(x, pick)).sum(),
            _ => 0,
        }
    }
    fn find<'a>(
        v: &'a mut Value,
        k: &mut usize,
        pick: &dyn Fn(&Value) -> bool,
    ) -> Option<&'a mut Value> {
        if pick(v) {
            if *k == 0 {
                return Some(v);
            }
            *k -= 1;
        }
        match v {
            Value::Array(a) => a.iter_mut().find_map(|x| find(x, k, pick)),
            Value::Object(o) => o.values_mut().find_map(|x| find(x, k, pick)),
            _ => None,
        }
    }
    let n = count(v, pick);
    if n == 0 {
        return None;
    }
    let mut k = k % n;
    find(v, &mut k, pick)
}

fn element<'a>(doc: &'a mut Value, array: &str, k: usize) -> Option<&'a mut Value> {
    let a = doc.get_mut(array)?.as_array_mut()?;
    let n = a.len();
    (n > 0).then(|| &mut a[k % n])
}

/// Sets `key` when `v` is an object (a mutation may have turned it into something else).
fn set(v: &mut Value, key: &str, x: Value) {
    if let Some(o) = v.as_object_mut() {
        o.insert(key.into(), x);
    }
}

fn structured(doc: &mut Value, m: &Mutation) {
    match *m {
        Mutation::Number(k, v) => {
            if let Some(x) = nth(doc, k, &|v| v.is_number()) {
                let e = EVIL[v];
                *x = if e.fract() == 0.0 && e.abs() < 1e19 {
                    json!(e as i64)
                } else {
                    json!(e)
                };
            }
        }
        Mutation::RemoveKey(k, j) => {
            if let Some(Value::Object(o)) =
                nth(doc, k, &|v| v.as_object().is_some_and(|o| !o.is_empty()))
            {
                let key = o.keys().nth(j % o.len()).cloned().unwrap();
                o.remove(&key);
            }
        }
        Mutation::Retype(k, t) => {
            if let Some(x) = nth(doc, k, &|_| true) {
                *x = [json!(null), json!("x"), json!([]), json!({}), json!(true)][t].clone();
            }
        }
        Mutation::Child(a, b) => {
            if let Some(n) = element(doc, "nodes", a) {
                set(n, "children", json!([b]));
            }
        }
        Mutation::Accessor(k, what) => {
            if let Some(a) = element(doc, "accessors", k) {
                match what {
                    0 => set(a, "count", json!(1u64 << 31)),
                    1 => set(a, "count", json!(u32::MAX)),
                    2 => set(a, "count", json!(1u64 << 24)),
                    3 => set(a, "componentType", json!(5121)),
                    4 => set(a, "componentType", json!(5120)),
                    5 => set(a, "componentType", json!(5125)),
                    6 => set(a, "type", json!("VEC2")),
                    7 => set(a, "type", json!("MAT4")),
                    8 => set(a, "type", json!("SCALAR")),
                    9 => set(a, "byteOffset", json!(u32::MAX - 3)),
                    10 => set(a, "normalized", json!(true)),
                    _ => {
                        let _ = a.as_object_mut().map(|o| o.remove("bufferView"));
                    }
                }
            }
        }
        Mutation::View(k, what) => {
            if let Some(v) = element(doc, "bufferViews", k) {
                match what {
                    0 => set(v, "byteOffset", json!(u32::MAX)),
                    1 => set(v, "byteOffset", json!(1)),
                    2 => set(v, "byteLength", json!(u64::from(u32::MAX) * 4)),
                    3 => set(v, "byteLength", json!(0)),
                    4 => set(v, "byteStride", json!(4)),
                    5 => set(v, "byteStride", json!(252)),
                    6 => set(v, "buffer", json!(7)),
                    _ => set(v, "byteOffset", json!(-8)),
                }
            }
        }
        Mutation::Buffer(what) => match what {
            0 => {
                let _ = doc.as_object_mut().map(|o| o.remove("buffers"));
            }
            1 => set(doc, "buffers", json!([])),
            _ => {
                if let Some(b) = element(doc, "buffers", 0) {
                    match what {
                        2 => set(b, "uri", json!("missing.bin")),
                        3 => set(b, "uri", json!("../../etc/passwd")),
                        4 => set(b, "uri", json!("/dev/zero")),
                        5 => set(b, "byteLength", json!(1u64 << 40)),
                        _ => set(b, "uri", json!("data:application/octet-stream;base64,AAAA")),
                    }
                }
            }
        },
        Mutation::Instances(a, n) => {
            let node = json!(a);
            set(doc, "scenes", json!([{"nodes": vec![node; n]}]));
            set(doc, "scene", json!(0));
        }
        _ => {}
    }
}

fn raw(b: &mut Vec<u8>, m: &Mutation) {
    if b.is_empty() {
        return;
    }
    let n = b.len();
    match m {
        Mutation::FlipBit(at, bit) => b[at % n] ^= 1 << bit,
        Mutation::SetByte(at, v) => b[at % n] = *v,
        Mutation::Truncate(per_mille) => b.truncate(n * usize::from(*per_mille) / 1000),
        Mutation::Insert(at, bytes) => {
            let at = at % n;
            b.splice(at..at, bytes.iter().copied());
        }
        _ => {}
    }
}
