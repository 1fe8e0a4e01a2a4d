use geo::Coord;
use serde::de::{self, Visitor};
use serde::{Deserializer, Serializer};

/// A plain value stored in a fixed number of little-endian bytes.
pub trait Flat: Copy {
    /// The bytes one value takes.
    const SIZE: usize;
    /// Appends the value's bytes.
    fn put(&self, out: &mut Vec<u8>);
    /// Reads a value from exactly [`Flat::SIZE`] bytes.
    fn get(b: &[u8]) -> Self;
}

macro_rules! flat_number {
    ($($t:ty),*) => {$(
        impl Flat for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline]
            fn put(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            #[inline]
            fn get(b: &[u8]) -> Self {
                let mut a = [0u8; std::mem::size_of::<$t>()];
                a.copy_from_slice(b);
                <$t>::from_le_bytes(a)
            }
        }
    )*};
}
flat_number!(u8, u16, u32, u64, i32, i64, f32, f64);

impl Flat for usize {
    const SIZE: usize = 8;
    #[inline]
    fn put(&self, out: &mut Vec<u8>) {
        (*self as u64).put(out);
    }
    #[inline]
    fn get(b: &[u8]) -> Self {
        u64::get(b) as usize
    }
}

impl Flat for bool {
    const SIZE: usize = 1;
    #[inline]
    fn put(&self, out: &mut Vec<u8>) {
        out.push(u8::from(*self));
    }
    #[inline]
    fn get(b: &[u8]) -> Self {
        b[0] != 0
    }
}

impl<T: Flat, const N: usize> Flat for [T; N] {
    const SIZE: usize = T::SIZE * N;
    #[inline]
    fn put(&self, out: &mut Vec<u8>) {
        for x in self {
            x.put(out);
        }
    }
    #[inline]
    fn get(b: &[u8]) -> Self {
        std::array::from_fn(|i| T::get(&b[i * T::SIZE..(i + 1) * T::SIZE]))
    }
}

impl<A: Flat, B: Flat> Flat for (A, B) {
    const SIZE: usize = A::SIZE + B::SIZE;
    #[inline]
    fn put(&self, out: &mut Vec<u8>) {
        self.0.put(out);
        self.1.put(out);
    }
    #[inline]
    fn get(b: &[u8]) -> Self {
        (A::get(&b[..A::SIZE]), B::get(&b[A::SIZE..]))
    }
}

impl Flat for Coord<f64> {
    const SIZE: usize = 16;
    #[inline]
    fn put(&self, out: &mut Vec<u8>) {
        self.x.put(out);
        self.y.put(out);
    }
    #[inline]
    fn get(b: &[u8]) -> Self {
        Coord { x: f64::get(&b[..8]), y: f64::get(&b[8..]) }
    }
}

fn encode<T: Flat>(v: &[T]) -> Vec<u8> {
    let mut out = Vec::with_capacity(v.len() * T::SIZE);
    for x in v {
        x.put(&mut out);
    }
    out
}

fn decode<T: Flat, E: de::Error>(b: &[u8]) -> Result<Vec<T>, E> {
    if T::SIZE == 0 || b.len() % T::SIZE != 0 {
        return Err(E::custom(format!("{} bytes are not a whole number of {}-byte values", b.len(), T::SIZE)));
    }
    Ok(b.chunks_exact(T::SIZE).map(T::get).collect())
}

struct BytesOf<T>(std::marker::PhantomData<T>);

impl<T: Flat> Visitor<'_> for BytesOf<T> {
    type Value = Vec<T>;
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "a byte string of {}-byte values", T::SIZE)
    }
    fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<Self::Value, E> {
        decode(v)
    }
}

/// `#[serde(with = "viaplan_store::flat")]` on a `Vec<T: Flat>`: one byte string.
///
/// ```
/// #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
/// struct S(#[serde(with = "viaplan_store::flat")] Vec<[u32; 3]>);
/// let s = S(vec![[1, 2, 3], [4, 5, u32::MAX]]);
/// let cfg = bincode::config::standard();
/// let bytes = bincode::serde::encode_to_vec(&s, cfg).unwrap();
/// let (back, _): (S, usize) = bincode::serde::decode_from_slice(&bytes, cfg).unwrap();
/// assert_eq!(back, s);
/// ```
pub mod flat {
    use super::*;

    /// Writes the values as one byte string.
    ///
    /// # Errors
    /// The serializer's.
    pub fn serialize<T: Flat, S: Serializer>(v: &[T], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(&encode(v))
    }

    /// Reads what [`serialize`] wrote.
    ///
    /// # Errors
    /// A byte string that is not a whole number of values, or the deserializer's.
    pub fn deserialize<'de, T: Flat, D: Deserializer<'de>>(d: D) -> Result<Vec<T>, D::Error> {
        d.deserialize_bytes(BytesOf(std::marker::PhantomData))
    }
}

/// A borrowed slice written as [`flat`] writes it (one byte string), for tuples and other
/// places a field attribute cannot reach; read back as a [`FlatVec`].
///
/// ```
/// use viaplan_store::{FlatRef, FlatVec};
/// let cfg = bincode::config::standard();
/// let bytes = bincode::serde::encode_to_vec((FlatRef(&[1u32, 2, 3][..]), 7u8), cfg).unwrap();
/// let ((back, seven), _): ((FlatVec<u32>, u8), usize) = bincode::serde::decode_from_slice(&bytes, cfg).unwrap();
/// assert_eq!((back.0, seven), (vec![1, 2, 3], 7));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct FlatRef<'a, T>(pub &'a [T]);

impl<T: Flat> serde::Serialize for FlatRef<'_, T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        flat::serialize(self.0, s)
    }
}

/// The values a [`FlatRef`] (or [`flat`]) wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FlatVec<T>(pub Vec<T>);

impl<'de, T: Flat> serde::Deserialize<'de> for FlatVec<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        flat::deserialize(d).map(FlatVec)
    }
}

/// `#[serde(with = "viaplan_store::nested")]` on a `Vec<Vec<T: Flat>>`: the lengths and all
/// values, two byte strings.
///
/// ```
/// #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
/// struct S(#[serde(with = "viaplan_store::nested")] Vec<Vec<f64>>);
/// let s = S(vec![vec![1.5], vec![], vec![-0.0, f64::INFINITY]]);
/// let cfg = bincode::config::standard();
/// let bytes = bincode::serde::encode_to_vec(&s, cfg).unwrap();
/// let (back, _): (S, usize) = bincode::serde::decode_from_slice(&bytes, cfg).unwrap();
/// assert_eq!(format!("{back:?}"), format!("{s:?}"));
/// ```
pub mod nested {
    use super::*;
    use serde::{Deserialize, Serialize};

    #[derive(Serialize, Deserialize)]
    struct Parts(#[serde(with = "super::flat")] Vec<u32>, #[serde(with = "super::flat")] Vec<u8>);

    /// Writes the lengths, then every value.
    ///
    /// # Errors
    /// The serializer's.
    pub fn serialize<T: Flat, S: Serializer>(v: &[Vec<T>], s: S) -> Result<S::Ok, S::Error> {
        let lens: Vec<u32> = v.iter().map(|x| x.len() as u32).collect();
        let all: Vec<T> = v.iter().flatten().copied().collect();
        Parts(lens, encode(&all)).serialize(s)
    }

    /// Reads what [`serialize`] wrote.
    ///
    /// # Errors
    /// Lengths that do not add up to the values, or the deserializer's.
    pub fn deserialize<'de, T: Flat, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<T>>, D::Error> {
        let Parts(lens, bytes) = Parts::deserialize(d)?;
        let total: u64 = lens.iter().map(|&l| u64::from(l)).sum();
        if total.checked_mul(T::SIZE as u64) != Some(bytes.len() as u64) {
            return Err(de::Error::custom(format!(
                "{} lists of {total} values in all do not fit {} bytes",
                lens.len(),
                bytes.len()
            )));
        }
        let mut chunks = bytes.chunks_exact(T::SIZE);
        Ok(lens.iter().map(|&l| chunks.by_ref().take(l as usize).map(T::get).collect()).collect())
    }
}

/// `#[serde(with = "viaplan_store::polygons")]` on a `Vec<Polygon<f64>>`: per polygon its
/// number of rings, per ring its number of points, then every point, in flat arrays.
///
/// ```
/// use geo::polygon;
/// #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
/// struct S(#[serde(with = "viaplan_store::polygons")] Vec<geo::Polygon<f64>>);
/// let s = S(vec![polygon![(x: 0., y: 0.), (x: 1., y: 0.), (x: 0., y: 1.)]]);
/// let cfg = bincode::config::standard();
/// let bytes = bincode::serde::encode_to_vec(&s, cfg).unwrap();
/// assert_eq!(bincode::serde::decode_from_slice::<S, _>(&bytes, cfg).unwrap().0, s);
/// ```
pub mod polygons {
    use super::*;
    use geo::{LineString, Polygon};
    use serde::{Deserialize, Serialize};

    #[derive(Serialize, Deserialize)]
    struct Parts(
        #[serde(with = "super::flat")] Vec<u32>,
        #[serde(with = "super::flat")] Vec<u32>,
        #[serde(with = "super::flat")] Vec<Coord<f64>>,
    );

    /// Writes the polygons.
    ///
    /// # Errors
    /// The serializer's.
    pub fn serialize<S: Serializer>(polys: &[Polygon<f64>], s: S) -> Result<S::Ok, S::Error> {
        let (mut rings, mut lens, mut pts) = (Vec::new(), Vec::new(), Vec::new());
        for p in polys {
            rings.push(1 + p.interiors().len() as u32);
            for r in std::iter::once(p.exterior()).chain(p.interiors()) {
                lens.push(r.0.len() as u32);
                pts.extend_from_slice(&r.0);
            }
        }
        Parts(rings, lens, pts).serialize(s)
    }

    /// Reads what [`serialize`] wrote.
    ///
    /// # Errors
    /// Counts that do not add up, or the deserializer's.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Polygon<f64>>, D::Error> {
        let Parts(rings, lens, pts) = Parts::deserialize(d)?;
        let n_rings: u64 = rings.iter().map(|&r| u64::from(r)).sum();
        let n_pts: u64 = lens.iter().map(|&l| u64::from(l)).sum();
        if n_rings != lens.len() as u64 || n_pts != pts.len() as u64 || rings.contains(&0) {
            return Err(de::Error::custom("polygon ring and point counts do not add up"));
        }
        let (mut li, mut at) = (0usize, 0usize);
        let mut ring = || {
            let l = lens[li] as usize;
            li += 1;
            at += l;
            // The points as stored (a ring is closed already; `LineString::new` keeps them).
            LineString::new(pts[at - l..at].to_vec())
        };
        Ok(rings
            .iter()
            .map(|&r| {
                let ext = ring();
                let holes = (1..r).map(|_| ring()).collect();
                Polygon::new(ext, holes)
            })
            .collect())
    }
}

/// `#[serde(with = "viaplan_store::optional_text")]` on an `Option<String>`: the text as a byte
/// string, so that a damaged length is refused against the bytes there are (a decoder never
/// reserves memory for a length it has not seen the bytes of).
///
/// ```
/// #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
/// struct S(#[serde(with = "viaplan_store::optional_text")] Option<String>);
/// let cfg = bincode::config::standard();
/// for s in [S(Some("Rue Grimaldi".into())), S(None)] {
///     let bytes = bincode::serde::encode_to_vec(&s, cfg).unwrap();
///     assert_eq!(bincode::serde::decode_from_slice::<S, _>(&bytes, cfg).unwrap().0, s);
/// }
/// ```
pub mod optional_text {
    use super::*;
    use serde::{Deserialize, Serialize};

    struct Out<'a>(&'a str);

    impl Serialize for Out<'_> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            s.serialize_bytes(self.0.as_bytes())
        }
    }

    struct In(String);

    impl<'de> Deserialize<'de> for In {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl Visitor<'_> for V {
                type Value = In;
                fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                    f.write_str("text as bytes")
                }
                fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<In, E> {
                    String::from_utf8(v.to_vec()).map(In).map_err(|_| E::custom("text that is not UTF-8"))
                }
            }
            d.deserialize_bytes(V)
        }
    }

    /// Writes the text, if any.
    ///
    /// # Errors
    /// The serializer's.
    pub fn serialize<S: Serializer>(v: &Option<String>, s: S) -> Result<S::Ok, S::Error> {
        v.as_deref().map(Out).serialize(s)
    }

    /// Reads what [`serialize`] wrote.
    ///
    /// # Errors
    /// Bytes that are not UTF-8, or the deserializer's.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
        Ok(Option::<In>::deserialize(d)?.map(|t| t.0))
    }
}
