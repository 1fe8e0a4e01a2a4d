//! A prepared planner saved as independent parts (each a bincode blob), so that loading
//! decodes the big ones (the free space, the triangulation, the visibility graph) in parallel.

use serde::de::{self, DeserializeOwned, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer, ser};
use std::borrow::Cow;

/// The encoding of prepared files and of their parts: little-endian, fixed-width integers.
pub(crate) fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_little_endian().with_fixed_int_encoding()
}

/// One part: its bytes, written as a byte string (a length and the bytes).
pub(crate) struct Part<'a>(Cow<'a, [u8]>);

impl Part<'_> {
    /// Encodes `value` as a part.
    pub(crate) fn of<T: Serialize, E: ser::Error>(value: &T) -> Result<Part<'static>, E> {
        bincode::serde::encode_to_vec(value, config()).map(|b| Part(Cow::Owned(b))).map_err(E::custom)
    }

    /// Its size in bytes.
    pub(crate) fn len(&self) -> usize {
        self.0.len()
    }

    /// Decodes the part, which must be used to its last byte.
    pub(crate) fn decode<T: DeserializeOwned>(&self) -> Result<T, String> {
        let (value, used) = bincode::serde::decode_from_slice(&self.0, config()).map_err(|e| e.to_string())?;
        if used != self.0.len() {
            return Err(format!("a part ends {} bytes before its end", self.0.len() - used));
        }
        Ok(value)
    }
}

impl Serialize for Part<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(&self.0)
    }
}

impl<'de> Deserialize<'de> for Part<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Part<'de>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("the bytes of a part")
            }
            fn visit_borrowed_bytes<E: de::Error>(self, v: &'de [u8]) -> Result<Self::Value, E> {
                Ok(Part(Cow::Borrowed(v)))
            }
            fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<Self::Value, E> {
                Ok(Part(Cow::Owned(v.to_vec())))
            }
            fn visit_byte_buf<E: de::Error>(self, v: Vec<u8>) -> Result<Self::Value, E> {
                Ok(Part(Cow::Owned(v)))
            }
        }
        d.deserialize_bytes(V)
    }
}

/// Parts smaller than this in all are decoded one after the other: starting the thread pool
/// would cost more than it saves (a fresh process loading a small map).
const PARALLEL_BYTES: usize = 1 << 20;

/// `a` and `b` at once (rayon) when `parts` are big enough to gain from it, else in turn.
pub(crate) fn join<A: Send, B: Send>(
    parts: &[&Part<'_>],
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    if parts.iter().map(|p| p.len()).sum::<usize>() >= PARALLEL_BYTES { rayon::join(a, b) } else { (a(), b()) }
}
