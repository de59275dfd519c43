//! A multiplicative hasher for integer keys (vertex bit patterns, edge and vertex ids): mesh
//! reading and the scan passes hash tens of millions of keys, and SipHash is several times
//! slower for such keys.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Rotate-xor-multiply hasher (the FxHash scheme) for integer keys.
#[derive(Default)]
pub(crate) struct FastHasher(u64);

impl Hasher for FastHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.write_u64(i as u64);
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// A hash map keyed by integers with [`FastHasher`].
pub(crate) type FastMap<K, V> = HashMap<K, V, BuildHasherDefault<FastHasher>>;

/// Key of the undirected edge `{a, b}`.
pub(crate) fn edge_key(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    ((lo as u64) << 32) | hi as u64
}

/// A corner's coordinate bit patterns as one map key. Hashed as two words (x and y packed,
/// then z): `[u32; 3]` hashes as a byte slice, one hasher round per byte, which made the
/// vertex merge of a 5 M-triangle file spend a third of its time hashing.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) struct CornerKey(pub(crate) [u32; 3]);

impl std::hash::Hash for CornerKey {
    fn hash<H: Hasher>(&self, state: &mut H) {
        let [x, y, z] = self.0;
        state.write_u64(((x as u64) << 32) | y as u64);
        state.write_u32(z);
    }
}

/// [`FastHasher`] with a final rotation: two rounds alone leave the low bits (the bucket
/// index) depending on the low bits of the coordinates only, which are all zero in a CAD
/// export's round numbers; the rotation brings the well-mixed high bits down.
#[derive(Default)]
pub(crate) struct CornerHasher(FastHasher);

impl Hasher for CornerHasher {
    fn finish(&self) -> u64 {
        self.0.finish().rotate_left(26)
    }
    fn write(&mut self, bytes: &[u8]) {
        self.0.write(bytes)
    }
    fn write_u32(&mut self, i: u32) {
        self.0.write_u32(i)
    }
    fn write_u64(&mut self, i: u64) {
        self.0.write_u64(i)
    }
}

/// A map from corner bit patterns, for merging a triangle soup's vertices.
pub(crate) type CornerMap<V> = HashMap<CornerKey, V, BuildHasherDefault<CornerHasher>>;
